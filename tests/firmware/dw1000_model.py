"""A register-level model of the DW1000, driven by the C driver's SPI transactions.

It is written from the DW1000 User Manual (v2.12), independently of the driver's
dw1000_regs.h, so the two cross-check each other: the model parses each SPI transaction octet
by octet (octet 0: bit 7 write, bit 6 sub-index present, bits 5..0 register file; octet 1:
bit 7 extended address, bits 6..0 sub-address; octet 2: sub-address bits 14..7), holds the
register files the driver touches with their real ids, lengths and reset values, and refuses
(records in `errors`) any access to an unknown register file, outside a file, across or beside
a defined sub-register, a write to a read-only register or a read of a write-only one. A
header octet or a register number that is off by one therefore fails a test.

Simulated effects:
  * reset (hard, or PMSC soft reset on the crystal clock), INIT state on the crystal clock
    until the PLL locks; the SPI clock must be slow (<= 3 MHz) until then;
  * CPLOCK as the chip has it: a latched event, set when the clock PLL's lock is detected and
    cleared only by writing 1 to it. The detector is reliable only with EC_CTRL PLLLDT set (User
    Manual 7.2.37.1); the model takes the worst case and never raises CPLOCK without it. The
    lock is detected once per reset (at the first access with the PLL locked and PLLLDT set);
  * OTP reads are reliable only on the crystal clock (Decawave's reference driver forces
    SYSCLKS = 01 before them): an OTP read on the PLL clock is an error;
  * the LDE microcode load (PMSC_CTRL0 = 0x0301, OTP_CTRL LDELOAD, 150 us, 0x0200): a receiver
    enabled without it is an error (its timestamps would be wrong);
  * OTP reads (OTP_ADDR, OTP_CTRL OTPRDEN|OTPREAD, OTP_RDAT);
  * TXSTRT (immediate or TXDLYS at DX_TIME with its low 9 bits ignored): the frame goes on the
    `Air` with a CRC-16/KERMIT FCS, TX_TIME = RMARKER time + TX_ANTD, then TXFRB..TXFRS at the
    end of the frame; WAIT4RESP turns the receiver on afterwards;
  * RXENAB while the receiver is already on (waiting after WAIT4RESP, or for a frame that never
    came) is an error: the receiver must be switched off (TRXOFF) first;
  * reception of a frame that matches the receiver's channel, PRF, preamble code and data
    rate: RX_FINFO, RX_BUFFER, RX_TIME = RMARKER arrival - LDE_RXANTD, then RXPRD..RXFCG (or
    RXFCE for a bad FCS, RXPHE for an injected PHY header error); the frame wait timeout
    (RX_FWTO, SYS_CFG RXWTOE) raises RXRFTO;
  * SYS_STATUS write-1-to-clear, IRQS = (SYS_STATUS & SYS_MASK) != 0, the IRQ line with the
    HIRQ_POL polarity; SYS_TIME on its 512-tick grid.

Time: the `Air` holds one ideal global clock in ticks (1/63.8976 GHz); each model maps it to
its own 40-bit counter with an offset and a drift. Physical antenna delays (the part of the
radio the TX_ANTD / LDE_RXANTD registers exist to cancel) are model parameters.

Delayed transmission (User Manual 3.3): DX_TIME is the RMARKER's raw time, the preamble starts
one synchronisation header earlier (the "internal start time"). A start time that has already
passed when TXSTRT|TXDLYS is written raises HPDWARN, and the chip waits for the 40-bit counter to
come round again: the frame leaves about 17 s later unless a TRXOFF cancels it (a TRXOFF cancels
any transmission whose preamble has not started). A delayed TX commanded so close that the
transmitter's power-up (TX_POWERUP_US, "a few microseconds" in 3.3) does not fit before the
preamble is an error: its first preamble symbols would not be sent.

Model simplifications (stated, not hidden): frames are heard only by a receiver that is on
when their preamble arrives; overlapping frames at one receiver: the later one is lost; an
SPI transaction takes no time on the air's clock (the test harness may add it); receive
quality registers read as zero.
"""
from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass

TICK_HZ = 63_897_600_000
TS_MASK = (1 << 40) - 1
C_AIR = 299_702_547  # m/s, the protocol's constant (Decawave's value for air)
SPI_SLOW_MAX_HZ = 3_000_000  # User Manual 2.2.1: SPI <= 3 MHz until the PLL runs
PLL_LOCK_US = 100            # model: crystal start and PLL lock after a reset
LDE_LOAD_US = 150
TX_POWERUP_US = 10           # model: the transmitter's power-up before a delayed preamble (3.3)

# ---------------------------------------------------------------------------- register map


@dataclass(frozen=True)
class Sub:
    offset: int
    length: int
    name: str
    access: str = "RW"  # RW, RO, WO; SRW for registers with special write semantics
    reset: int = 0


@dataclass(frozen=True)
class RegFile:
    id: int
    name: str
    length: int
    subs: tuple[Sub, ...] = ()
    access: str = "RW"
    reset: int = 0

    def regions(self) -> tuple[Sub, ...]:
        return self.subs or (Sub(0, self.length, self.name, self.access, self.reset),)


def _f(id: int, name: str, length: int, access: str = "RW", reset: int = 0, subs=()) -> RegFile:
    return RegFile(id, name, length, tuple(subs), access, reset)


# Ids, lengths and reset values from the User Manual's register descriptions (chapter 7).
# Files whose sub-registers are listed may only be accessed within one listed sub-register.
REGISTER_FILES: dict[int, RegFile] = {r.id: r for r in [
    _f(0x00, "DEV_ID", 4, "RO", 0xDECA0130),
    _f(0x01, "EUI", 8, "RW", 0xFFFFFFFF00000000),
    _f(0x03, "PANADR", 4, "RW", 0xFFFFFFFF),
    _f(0x04, "SYS_CFG", 4, "RW", 0x00001200),
    _f(0x06, "SYS_TIME", 5, "RO"),
    _f(0x08, "TX_FCTRL", 5, "RW", 0x0015400C),
    _f(0x09, "TX_BUFFER", 1024, "WO"),
    _f(0x0A, "DX_TIME", 5, "RW"),
    _f(0x0C, "RX_FWTO", 2, "RW"),
    _f(0x0D, "SYS_CTRL", 4, "SRW"),
    _f(0x0E, "SYS_MASK", 4, "RW"),
    _f(0x0F, "SYS_STATUS", 5, "SRW"),
    _f(0x10, "RX_FINFO", 4, "RO"),
    _f(0x11, "RX_BUFFER", 1024, "RO"),
    _f(0x12, "RX_FQUAL", 8, "RO"),
    _f(0x13, "RX_TTCKI", 4, "RO"),
    _f(0x14, "RX_TTCKO", 5, "RO"),
    _f(0x15, "RX_TIME", 14, "RO"),
    _f(0x17, "TX_TIME", 10, "RO"),
    _f(0x18, "TX_ANTD", 2, "RW"),
    _f(0x19, "SYS_STATE", 5, "RO"),
    _f(0x1A, "ACK_RESP_T", 4, "RW"),
    _f(0x1D, "RX_SNIFF", 4, "RW"),
    _f(0x1E, "TX_POWER", 4, "RW", 0x1E080222),
    # Reset: channel 5, 16 MHz PRF, preamble code 4 (the default configuration of 2.5).
    _f(0x1F, "CHAN_CTRL", 4, "RW", 0x21040055),
    _f(0x21, "USR_SFD", 41, "RW"),
    _f(0x23, "AGC_CTRL", 33, subs=[
        Sub(0x02, 2, "AGC_CTRL1", reset=0x0001), Sub(0x04, 2, "AGC_TUNE1", reset=0x8870),
        Sub(0x0C, 4, "AGC_TUNE2"), Sub(0x12, 2, "AGC_TUNE3"),
        Sub(0x1E, 3, "AGC_STAT1", "RO")]),
    # EC_CTRL reset value taken as 0 (PLLLDT clear): the worst case; the reference driver sets
    # PLLLDT after every reset whatever the value.
    _f(0x24, "EXT_SYNC", 12, subs=[
        Sub(0x00, 4, "EC_CTRL"), Sub(0x04, 4, "EC_RXTC", "RO"), Sub(0x08, 4, "EC_GOLP", "RO")]),
    _f(0x26, "GPIO_CTRL", 44),
    _f(0x27, "DRX_CONF", 40, subs=[
        Sub(0x02, 2, "DRX_TUNE0b"), Sub(0x04, 2, "DRX_TUNE1a"), Sub(0x06, 2, "DRX_TUNE1b"),
        Sub(0x08, 4, "DRX_TUNE2"), Sub(0x20, 2, "DRX_SFDTOC"), Sub(0x24, 2, "DRX_PRETOC"),
        Sub(0x26, 2, "DRX_TUNE4H")]),
    _f(0x28, "RF_CONF", 58, subs=[
        Sub(0x00, 4, "RF_CONF"), Sub(0x0B, 1, "RF_RXCTRLH"), Sub(0x0C, 4, "RF_TXCTRL"),
        Sub(0x2C, 4, "RF_STATUS", "RO")]),
    _f(0x2A, "TX_CAL", 52, subs=[
        Sub(0x00, 2, "TC_SARC"), Sub(0x03, 3, "TC_SARL", "RO"), Sub(0x06, 2, "TC_SARW", "RO"),
        Sub(0x08, 1, "TC_PG_CTRL"), Sub(0x09, 2, "TC_PG_STATUS", "RO"),
        Sub(0x0B, 1, "TC_PGDELAY"), Sub(0x0C, 1, "TC_PGTEST")]),
    _f(0x2B, "FS_CTRL", 21, subs=[
        Sub(0x07, 4, "FS_PLLCFG"), Sub(0x0B, 1, "FS_PLLTUNE"), Sub(0x0E, 1, "FS_XTALT")]),
    _f(0x2C, "AON", 12),
    _f(0x2D, "OTP_IF", 19, subs=[
        Sub(0x00, 4, "OTP_WDAT"), Sub(0x04, 2, "OTP_ADDR"), Sub(0x06, 2, "OTP_CTRL", "SRW"),
        Sub(0x08, 2, "OTP_STAT", "RO"), Sub(0x0A, 4, "OTP_RDAT", "RO"),
        Sub(0x0E, 4, "OTP_SRDAT", "RO"), Sub(0x12, 1, "OTP_SF", "SRW")]),
    # LDE_IF is sparse: only these locations may be touched (7.2.47).
    _f(0x2E, "LDE_IF", 0x2806, subs=[
        Sub(0x0000, 2, "LDE_THRESH", "RO"), Sub(0x0806, 1, "LDE_CFG1", reset=0x0C),
        Sub(0x1000, 2, "LDE_PPINDX", "RO"), Sub(0x1002, 2, "LDE_PPAMPL", "RO"),
        Sub(0x1804, 2, "LDE_RXANTD"), Sub(0x1806, 2, "LDE_CFG2"), Sub(0x2804, 2, "LDE_REPC")]),
    _f(0x2F, "DIG_DIAG", 41),
    _f(0x36, "PMSC", 48, subs=[
        Sub(0x00, 4, "PMSC_CTRL0", "SRW", 0xF0300200), Sub(0x04, 4, "PMSC_CTRL1", reset=0x81020738),
        Sub(0x0C, 1, "PMSC_SNOZT"), Sub(0x26, 2, "PMSC_TXFSEQ"), Sub(0x28, 4, "PMSC_LEDC")]),
]}

# SYS_STATUS bits (7.2.17)
IRQS, CPLOCK = 1 << 0, 1 << 1
TXFRB, TXPRS, TXPHS, TXFRS = 1 << 4, 1 << 5, 1 << 6, 1 << 7
RXPRD, RXSFDD, LDEDONE, RXPHD = 1 << 8, 1 << 9, 1 << 10, 1 << 11
RXPHE, RXDFR, RXFCG, RXFCE = 1 << 12, 1 << 13, 1 << 14, 1 << 15
RXRFSL, RXRFTO, LDEERR = 1 << 16, 1 << 17, 1 << 18
RXOVRR, RXPTO, RXSFDTO, HPDWARN, AFFREJ = 1 << 20, 1 << 21, 1 << 26, 1 << 27, 1 << 29
# SYS_CTRL bits (7.2.15)
SFCST, TXSTRT, TXDLYS, TRXOFF, WAIT4RESP, RXENAB, RXDLYE = 1, 2, 4, 64, 128, 256, 512
# SYS_CFG bits (7.2.6)
HIRQ_POL, DIS_DRXB, RXWTOE, RXAUTR = 1 << 9, 1 << 12, 1 << 28, 1 << 29
# EC_CTRL (7.2.37.1): clock PLL lock detect tune
PLLLDT = 1 << 2


def crc16_kermit(data: bytes) -> int:
    """The 802.15.4 FCS: CRC-16 poly 0x1021 reflected, init 0 (check '123456789' = 0x2189)."""
    crc = 0
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = (crc >> 1) ^ 0x8408 if crc & 1 else crc >> 1
    return crc


@dataclass(frozen=True)
class PhyConfig:
    """The PHY settings of one transmission (TX side) or of the receiver (RX side)."""
    channel: int
    prf: int          # TXPRF / RXPRF code: 1 = 16 MHz, 2 = 64 MHz
    code: int
    rate: int         # TXBR code: 0 = 110k, 1 = 850k, 2 = 6.8M (RX: 0 if RXM110K else 2)
    psr: int          # preamble symbols (RX: unused, the receiver adapts)

    def heard_by(self, rx: PhyConfig) -> bool:
        """The receiver decodes 850k and 6.8M alike from the PHR; 110k needs RXM110K."""
        return (self.channel, self.prf, self.code) == (rx.channel, rx.prf, rx.code) and \
            (self.rate == 0) == (rx.rate == 0)


PSR_SYMBOLS = {0x0: 16, 0x1: 64, 0x5: 128, 0x9: 256, 0xD: 512, 0x2: 1024, 0x6: 1536, 0xA: 2048,
               0x3: 4096}


def air_time_ticks(psdu_len: int, cfg: PhyConfig) -> tuple[int, int]:
    """(SHR duration, PHR + data duration) in ticks, from the frame air time formula
    (DW1000 User Manual, the appendix on frame duration)."""
    tpsym = 1017.63e-9 if cfg.prf == 2 else 993.59e-9
    tdsym, nsfd = {2: (128.21e-9, 8), 1: (1025.64e-9, 8), 0: (8205.13e-9, 64)}[cfg.rate]
    tphr = 8205.13e-9 if cfg.rate == 0 else 1025.64e-9
    bits = 8 * psdu_len
    shr = (cfg.psr + nsfd) * tpsym
    rest = 21 * tphr + (bits + 48 * math.ceil(bits / 330)) * tdsym
    return round(shr * TICK_HZ), round(rest * TICK_HZ)


def ticks_us(ticks: int) -> float:
    return ticks * 1e6 / TICK_HZ


class ModelError(AssertionError):
    pass


# ---------------------------------------------------------------------------- the air


class Air:
    """Ideal global time and propagation between models; events run in time order."""

    def __init__(self) -> None:
        self.now = 0  # global ticks
        self._q: list[tuple[int, int, Callable[[], None]]] = []
        self._seq = itertools.count()
        self.nodes: list[Dw1000Model] = []
        self.frames: list[tuple[str, bytes, int]] = []  # (sender, psdu, rmarker global ticks)
        self.drop: Callable[[str, bytes], bool] = lambda sender, psdu: False  # a frame no one hears

    def attach(self, node: Dw1000Model) -> None:
        self.nodes.append(node)

    def at(self, t: int, fn: Callable[[], None]) -> None:
        heapq.heappush(self._q, (max(t, self.now), next(self._seq), fn))

    def next_event(self) -> int | None:
        return self._q[0][0] if self._q else None

    def run_until(self, t: int) -> None:
        while self._q and self._q[0][0] <= t:
            when, _, fn = heapq.heappop(self._q)
            self.now = when
            fn()
        self.now = max(self.now, t)

    def advance_us(self, us: float) -> None:
        self.run_until(self.now + round(us * 1e-6 * TICK_HZ))

    def now_us(self) -> int:
        return self.now * 1_000_000 // TICK_HZ

    def propagation_ticks(self, a: Dw1000Model, b: Dw1000Model) -> int:
        d = math.dist(a.position, b.position)
        return round(d / C_AIR * TICK_HZ)

    def transmit(self, sender: Dw1000Model, psdu: bytes, cfg: PhyConfig, start: int,
                 rmarker_antenna: int, shr: int, rest: int, phy_error: bool = False) -> None:
        self.frames.append((sender.name, psdu, rmarker_antenna))
        if self.drop(sender.name, psdu):
            return
        for node in self.nodes:
            if node is sender:
                continue
            prop = self.propagation_ticks(sender, node)
            node.incoming(psdu, cfg, start + prop, rmarker_antenna + prop, rmarker_antenna + prop + rest,
                          phy_error)


# ---------------------------------------------------------------------------- the chip


@dataclass
class Transaction:
    write: bool
    reg: int
    sub: int
    data: bytes
    header_len: int


class Dw1000Model:
    def __init__(self, name: str = "dw", air: Air | None = None, *, position=(0.0, 0.0, 0.0),
                 clock_offset: int = 0, drift_ppm: float = 0.0, tx_delay: int = 16436,
                 rx_delay: int = 16436, otp: dict[int, int] | None = None,
                 dev_id: int = 0xDECA0130, strict: bool = True) -> None:
        self.name = name
        self.air = air or Air()
        self.air.attach(self)
        self.position = position
        self.clock_offset = clock_offset
        self.drift_ppb = round(drift_ppm * 1000)
        self.phys_tx_delay, self.phys_rx_delay = tx_delay, rx_delay
        self.otp = {0x004: 0x00000000, 0x01E: 0x0000000B} if otp is None else dict(otp)
        self.dev_id = dev_id
        self.strict = strict
        self.errors: list[str] = []
        self.log: list[Transaction] = []
        self.spi_hz = 1_000_000
        self.events: list[str] = []  # notable internal events, for tests (resets, LDE, ...)
        self.frames_sent = 0
        self.hard_reset()

    # ------------------------------------------------------------------ time

    def device_time(self, g: int | None = None) -> int:
        g = self.air.now if g is None else g
        return (self.clock_offset + g + (g * self.drift_ppb) // 1_000_000_000) & TS_MASK

    def global_after(self, device_ticks: int) -> int:
        """Global ticks that pass while this device's counter advances by device_ticks."""
        return device_ticks * 1_000_000_000 // (1_000_000_000 + self.drift_ppb)

    def _us(self, us: float) -> int:
        return round(us * 1e-6 * TICK_HZ)

    # ------------------------------------------------------------------ register file storage

    def _reset_registers(self) -> None:
        self.mem: dict[int, bytearray] = {}
        for f in REGISTER_FILES.values():
            buf = bytearray(f.length)
            for s in f.regions():
                buf[s.offset:s.offset + s.length] = s.reset.to_bytes(s.length, "little")
            self.mem[f.id] = buf
        self.mem[0x00][:] = self.dev_id.to_bytes(4, "little")

    def get(self, reg: int, sub: int = 0, length: int | None = None) -> int:
        """A register's value as the chip holds it (little-endian)."""
        f = REGISTER_FILES[reg]
        if length is None:
            length = next(s.length for s in f.regions() if s.offset == sub)
        return int.from_bytes(self.mem[reg][sub:sub + length], "little")

    def _set(self, reg: int, sub: int, length: int, value: int) -> None:
        self.mem[reg][sub:sub + length] = (value & ((1 << (8 * length)) - 1)).to_bytes(length, "little")

    @property
    def status(self) -> int:
        return self.get(0x0F, 0, 5)

    def _status_set(self, bits: int) -> None:
        self._set(0x0F, 0, 5, self.status | bits)

    @property
    def irq_line(self) -> bool:
        """The IRQ pin: IRQS with the polarity of SYS_CFG HIRQ_POL."""
        active = (self.status & self.get(0x0E, 0, 4) & ~IRQS & 0xFFFFFFFF) != 0
        return active if self.get(0x04, 0, 4) & HIRQ_POL else not active

    # ------------------------------------------------------------------ reset and clocks

    def hard_reset(self) -> None:
        self._reset_registers()
        self.in_reset = False
        self.lde_loaded = False
        self.lde_load_started: int | None = None
        self.pll_lock_at = self.air.now + self._us(PLL_LOCK_US)
        self.rx_enabled = False
        self.rx_gen = 0
        self.rx_busy_until: int | None = None
        self.tx_busy = False
        self.pending_w4r = False
        self.cplock_detected = False
        self.events.append("reset")

    def _sysclks(self) -> int:
        return self.get(0x36, 0, 1) & 0x3

    def pll_locked(self) -> bool:
        return self.air.now >= self.pll_lock_at

    def on_crystal_clock(self) -> bool:
        """The system clock is the 19.2 MHz crystal: forced (SYSCLKS = 01), or the PLL is
        not locked yet (INIT state)."""
        return self._sysclks() == 0x1 or not self.pll_locked()

    def _refresh(self) -> None:
        if self.lde_load_started is not None and self.air.now - self.lde_load_started >= self._us(LDE_LOAD_US):
            self.lde_loaded = True
            self.lde_load_started = None
            self.events.append("lde_loaded")
        s = self.status & ~IRQS
        if not self.cplock_detected and self.pll_locked() and self.get(0x24, 0, 4) & PLLLDT:
            self.cplock_detected = True  # latched until written 1 to
            s |= CPLOCK
            self.events.append("cplock")
        if s & self.get(0x0E, 0, 4) & 0xFFFFFFFF & ~IRQS:
            s |= IRQS
        self._set(0x0F, 0, 5, s)
        self._set(0x06, 0, 5, self.device_time() & ~0x1FF)

    def error(self, msg: str) -> None:
        self.errors.append(f"{self.name}: {msg}")

    # ------------------------------------------------------------------ SPI

    def set_spi_speed(self, hz: int) -> None:
        self.spi_hz = hz

    def transfer(self, mosi: bytes, claimed_header_len: int | None = None) -> bytes:
        """One SPI transaction (chip select low for the whole of mosi), interpreted octet by
        octet as the chip does. Returns MISO."""
        self._refresh()
        if self.spi_hz > SPI_SLOW_MAX_HZ and self.on_crystal_clock():
            self.error(f"SPI at {self.spi_hz} Hz while the DW1000 runs on its crystal clock")
        miso = bytearray()
        state, write, reg, sub, hlen = "h0", False, 0, 0, 0
        wdata = bytearray()
        rsnap = b""
        for b in mosi:
            if state == "h0":
                write, reg, hlen = bool(b & 0x80), b & 0x3F, 1
                state = "h1" if b & 0x40 else "data"
                miso.append(0)
            elif state == "h1":
                sub, hlen = b & 0x7F, 2
                state = "h2" if b & 0x80 else "data"
                miso.append(0)
            elif state == "h2":
                sub |= b << 7
                hlen, state = 3, "data"
                miso.append(0)
            else:
                if write:
                    wdata.append(b)
                    miso.append(0)
                else:
                    if not rsnap:
                        rsnap = bytes(self.mem.get(reg, b""))
                    i = sub + len(miso) - hlen
                    miso.append(rsnap[i] if i < len(rsnap) else 0)
        ndata = len(mosi) - hlen
        if claimed_header_len is not None and claimed_header_len != hlen:
            self.error(f"header says {hlen} octets, the driver sent {claimed_header_len}")
        ok = self._check_access(write, reg, sub, ndata)
        self.log.append(Transaction(write, reg, sub, bytes(wdata) if write else bytes(miso[hlen:]), hlen))
        if ok and write:
            self._write(reg, sub, bytes(wdata))
        return bytes(miso)

    def _check_access(self, write: bool, reg: int, sub: int, n: int) -> bool:
        f = REGISTER_FILES.get(reg)
        where = f"0x{reg:02X}:{sub:04X} len {n}"
        if f is None:
            self.error(f"access to unknown or reserved register file {where}")
            return False
        if n <= 0:
            self.error(f"transaction without data {where}")
            return False
        for s in f.regions():
            if s.offset <= sub and sub + n <= s.offset + s.length:
                if write and s.access == "RO":
                    self.error(f"write to read-only {s.name} {where}")
                    return False
                if not write and s.access == "WO":
                    self.error(f"read of write-only {s.name} {where}")
                    return False
                return True
        self.error(f"access {where} does not lie within one sub-register of {f.name}")
        return False

    # ------------------------------------------------------------------ write side effects

    def _write(self, reg: int, sub: int, data: bytes) -> None:
        if reg == 0x0F:  # SYS_STATUS: write 1 to clear; IRQS is read-only
            clear = int.from_bytes(data, "little") << (8 * sub)
            self._set(0x0F, 0, 5, self.status & ~(clear & ~IRQS))
            return
        if reg == 0x0D:  # SYS_CTRL: commands, self-clearing
            cmd = int.from_bytes(data, "little") << (8 * sub)
            self._command(cmd)
            return
        if reg == 0x36 and sub < 4:  # PMSC_CTRL0
            before = self.get(0x36, 0, 4)
            self.mem[reg][sub:sub + len(data)] = data
            self._pmsc(before, self.get(0x36, 0, 4), sub, len(data))
            return
        if reg == 0x2D and sub == 0x06:  # OTP_CTRL
            self._otp_ctrl(int.from_bytes(data, "little"))
            return
        if reg == 0x2D and sub == 0x12:  # OTP_SF: kicks are self-clearing
            if data[0] & 0x02:
                self.events.append("ldo_kick")
            return
        self.mem[reg][sub:sub + len(data)] = data

    def _pmsc(self, before: int, after: int, sub: int, n: int) -> None:
        touched_reset = sub <= 3 < sub + n
        old_sr, new_sr = before >> 28, after >> 28
        if touched_reset and new_sr != old_sr:
            if new_sr == 0x0:
                if (before & 0x3) != 0x1:
                    self.error("soft reset without forcing the crystal clock (SYSCLKS = 01)")
                self.in_reset = True
            elif new_sr == 0xF and self.in_reset:
                self.hard_reset()
                self.events.append("soft_reset")
            elif new_sr == 0xE:
                self.events.append("rx_reset")
                self._rx_off()
        if (after & 0x3) == 0x3:
            self.error("PMSC_CTRL0 SYSCLKS = 11 is reserved")

    def _otp_ctrl(self, v: int) -> None:
        if v & 0x8000:  # LDELOAD
            if (self.get(0x36, 0, 2) & 0xFFFF) != 0x0301:
                self.error("LDELOAD without PMSC_CTRL0 = 0x0301 (crystal clock + LDE clocks)")
            else:
                self.lde_load_started = self.air.now
                self.events.append("lde_load")
        if v & 0x0002:  # OTPREAD
            if not v & 0x0001:
                self.error("OTPREAD without OTPRDEN")
            if not self.on_crystal_clock():
                self.error("OTP read on the PLL clock (force the crystal, SYSCLKS = 01, first)")
            addr = self.get(0x2D, 0x04, 2) & 0x7FF
            self._set(0x2D, 0x0A, 4, self.otp.get(addr, 0))
            self.events.append(f"otp_read:{addr:#x}")
        self._set(0x2D, 0x06, 2, v & 0x0001)  # OTPREAD and LDELOAD clear themselves

    # ------------------------------------------------------------------ PHY configuration

    def tx_phy(self) -> PhyConfig:
        chan, fctrl = self.get(0x1F, 0, 4), self.get(0x08, 0, 5)
        psr = PSR_SYMBOLS.get((fctrl >> 18) & 0xF)
        if psr is None:
            self.error("invalid TXPSR/PE in TX_FCTRL")
            psr = 128
        if (fctrl >> 16) & 0x3 not in (1, 2):
            self.error("TXPRF must be 16 or 64 MHz")
        return PhyConfig(chan & 0xF, (fctrl >> 16) & 0x3, (chan >> 22) & 0x1F, (fctrl >> 13) & 0x3, psr)

    def rx_phy(self) -> PhyConfig:
        chan = self.get(0x1F, 0, 4)
        if (chan & 0xF) != (chan >> 4) & 0xF:
            self.error("TX and RX channels differ")
        if (chan >> 18) & 0x3 not in (1, 2):
            self.error("RXPRF must be 16 or 64 MHz")
        rate = 0 if self.get(0x04, 0, 4) & (1 << 22) else 2
        return PhyConfig((chan >> 4) & 0xF, (chan >> 18) & 0x3, (chan >> 27) & 0x1F, rate, 0)

    def _transceiver_ready(self, what: str) -> bool:
        if self.in_reset:
            self.error(f"{what} while held in soft reset")
            return False
        if self.on_crystal_clock():
            self.error(f"{what} on the crystal clock: the PLL must run")
            return False
        return True

    # ------------------------------------------------------------------ commands

    def _command(self, cmd: int) -> None:
        if cmd & TRXOFF:
            self._rx_off()
            self.tx_busy = False
            self.pending_w4r = False
            self.events.append("trxoff")
        if cmd & TXSTRT:
            self._tx_start(bool(cmd & TXDLYS), bool(cmd & WAIT4RESP), bool(cmd & SFCST))
        elif cmd & TXDLYS:
            self.error("TXDLYS without TXSTRT")
        if cmd & RXENAB:
            if cmd & TXSTRT:
                self.error("RXENAB together with TXSTRT")
            else:
                self._rx_on()
        if cmd & RXDLYE:
            self.error("delayed receive is not modelled")

    def _tx_start(self, delayed: bool, w4r: bool, no_fcs: bool) -> None:
        if not self._transceiver_ready("TXSTRT"):
            return
        if self.rx_enabled:
            self.error("TXSTRT while the receiver is on (turn it off first)")
            return
        if self.tx_busy:
            self.error("TXSTRT while a transmission is under way")
            return
        fctrl = self.get(0x08, 0, 5)
        tflen = fctrl & 0x3FF
        if (fctrl >> 22) & 0x3FF:
            self.error("TXBOFFS != 0 is not modelled")
        if tflen < 2 or tflen > 127:
            self.error(f"TX frame length {tflen} out of 2..127")
            return
        if no_fcs:
            self.error("SFCST (no FCS) is not modelled")
        cfg = self.tx_phy()
        payload = bytes(self.mem[0x09][:tflen - 2])
        fcs = crc16_kermit(payload)
        psdu = payload + bytes([fcs & 0xFF, fcs >> 8])
        shr, rest = air_time_ticks(len(psdu), cfg)
        now = self.air.now
        if delayed:
            dx = self.get(0x0A, 0, 5) & ~0x1FF
            lead = (dx - self.device_time(now)) & TS_MASK  # to the next time the counter reads dx
            if lead >= 1 << 39 or self.global_after(lead) < shr:
                # the internal start time has passed: HPDWARN, and the counter must come round
                self._status_set(HPDWARN)
                self.events.append("late_tx")
                if lead < 1 << 39:
                    lead += 1 << 40
            elif self.global_after(lead) - shr < self._us(TX_POWERUP_US):
                self.error(f"delayed TX commanded {ticks_us(self.global_after(lead) - shr):.1f} us before its "
                           f"preamble: the transmitter's power-up ({TX_POWERUP_US} us) does not fit")
            rmarker = now + self.global_after(lead)
            raw = dx
        else:
            rmarker = now + shr
            raw = self.device_time(rmarker)
        start = rmarker - shr
        self.tx_busy = True
        self.pending_w4r = w4r
        antd = self.get(0x18, 0, 2)
        stamp = (raw + antd) & TS_MASK
        end = rmarker + rest
        gen = self.rx_gen  # a TRXOFF (or reset) before the preamble starts cancels the frame

        def on_air() -> None:
            if gen == self.rx_gen and self.tx_busy:
                self.air.transmit(self, psdu, cfg, start + self.phys_tx_delay, rmarker + self.phys_tx_delay,
                                  shr, rest)

        def at_rmarker() -> None:
            if gen == self.rx_gen:
                self._set(0x17, 0, 5, stamp)
                self._set(0x17, 5, 5, raw)

        def at_end() -> None:
            if not self.tx_busy or gen != self.rx_gen:
                return
            self.tx_busy = False
            self.frames_sent += 1
            self._status_set(TXFRB | TXPRS | TXPHS | TXFRS)
            if self.pending_w4r:
                self.pending_w4r = False
                self._rx_on()

        self.air.at(rmarker, at_rmarker)
        self.air.at(end, at_end)
        if delayed:
            self.air.at(start, on_air)
        else:
            on_air()

    def _rx_on(self) -> None:
        if not self._transceiver_ready("RXENAB"):
            return
        if not self.lde_loaded:
            self.error("receiver enabled without the LDE microcode loaded (LDELOAD)")
        if self.tx_busy:
            self.error("RXENAB while transmitting")
            return
        if self.rx_enabled:
            self.error("RXENAB while the receiver is already on (TRXOFF first)")
        self.rx_gen += 1
        self.rx_enabled = True
        self.rx_cfg = self.rx_phy()
        self.rx_busy_until = None
        if self.get(0x04, 0, 4) & RXWTOE:
            units = self.get(0x0C, 0, 2)
            gen = self.rx_gen
            # one unit = 512 cycles of 499.2 MHz = 65536 ticks (1.0256 us)
            self.air.at(self.air.now + self.global_after(units * 65536), lambda: self._rx_timeout(gen))

    def _rx_off(self) -> None:
        self.rx_enabled = False
        self.rx_busy_until = None
        self.rx_gen += 1

    def _rx_timeout(self, gen: int) -> None:
        if gen != self.rx_gen or not self.rx_enabled or self.rx_busy_until is not None:
            return
        self._rx_off()
        self._status_set(RXRFTO)

    # ------------------------------------------------------------------ reception

    def incoming(self, psdu: bytes, cfg: PhyConfig, preamble_at: int, rmarker_at: int, end_at: int,
                 phy_error: bool = False) -> None:
        """A frame whose preamble reaches this antenna at global time preamble_at."""
        def at_preamble() -> None:
            if not self.rx_enabled or self.rx_busy_until is not None:
                return
            if not cfg.heard_by(self.rx_cfg):
                return  # another channel, PRF, code or data rate class: not heard
            self.rx_busy_until = end_at
            gen = self.rx_gen
            self.air.at(end_at + self.phys_rx_delay, lambda: self._rx_done(gen, psdu, cfg, rmarker_at, phy_error))
        self.air.at(preamble_at, at_preamble)

    def _rx_done(self, gen: int, psdu: bytes, cfg: PhyConfig, rmarker_at: int, phy_error: bool) -> None:
        if gen != self.rx_gen or not self.rx_enabled:
            return
        self.rx_enabled = False
        self.rx_busy_until = None
        self.rx_gen += 1
        if phy_error:
            self._status_set(RXPRD | RXSFDD | RXPHE)
            return
        n = len(psdu)
        self.mem[0x11][:n] = psdu
        # RXFLEN, RXBR and RXPRF of the frame; RXPSR/RXNSPL for 128 symbols; RXPACC
        finfo = n | (cfg.rate << 13) | (cfg.prf << 16) | (0x1 << 18) | (0x1 << 11) | (120 << 20)
        self._set(0x10, 0, 4, finfo)
        raw = self.device_time(rmarker_at + self.phys_rx_delay)
        stamp = (raw - self.get(0x2E, 0x1804, 2)) & TS_MASK
        self._set(0x15, 0, 5, stamp)
        self._set(0x15, 9, 5, raw)
        good = crc16_kermit(psdu[:-2]) == int.from_bytes(psdu[-2:], "little")
        self._status_set(RXPRD | RXSFDD | LDEDONE | RXPHD | RXDFR | (RXFCG if good else RXFCE))

    def inject(self, payload: bytes, *, after_us: float = 0.0, fcs_ok: bool = True,
               phy_error: bool = False, cfg: PhyConfig | None = None) -> int:
        """Deliver a frame from an imaginary sender with this receiver's own PHY settings;
        returns the global tick at which its RMARKER reaches the antenna."""
        fcs = crc16_kermit(payload) ^ (0 if fcs_ok else 0xFFFF)
        psdu = payload + bytes([fcs & 0xFF, fcs >> 8])
        if cfg is None:
            rx = getattr(self, "rx_cfg", None) or self.rx_phy()
            cfg = PhyConfig(rx.channel, rx.prf, rx.code, rx.rate, 128)
        shr, rest = air_time_ticks(len(psdu), cfg)
        start = self.air.now + self._us(after_us)
        self.incoming(psdu, cfg, start, start + shr, start + shr + rest, phy_error)
        return start + shr
