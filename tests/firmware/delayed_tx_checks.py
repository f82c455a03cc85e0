"""Delayed transmission through the radio ops' tx_start_at, on the DW1000 driver and the register
model: the cases and what each must show. The driver tests run them on the real build (no
problem may be found), the mutation tests on drivers with one register, bit or step of the
delayed-TX path changed (some problem must be found).

Each case runs on a fresh air: radio `a` sends, radio `b` listens 3 m away.
"""
from __future__ import annotations

from collections.abc import Callable

from .dw1000_harness import Bus, callback_errors
from .dw1000_model import HPDWARN, TICK_HZ, TS_MASK, Air, Dw1000Model

US = TICK_HZ // 1_000_000  # ticks per microsecond, near enough for leads
LONG_US = 20_000_000       # longer than the 40-bit counter's 17.2 s period
DX_TIME = 0x0A
SYS_TIME = 0x06


class Case:
    def __init__(self, ffi, lib, drift_ppm: float = 0.0) -> None:  # type: ignore[no-untyped-def]
        self.ffi, self.lib = ffi, lib
        self.air = Air()
        callback_errors.clear()
        self.a = Bus(ffi, lib, Dw1000Model("a", self.air, drift_ppm=drift_ppm, clock_offset=(1 << 40) - 40_000_000))
        self.b = Bus(ffi, lib, Dw1000Model("b", self.air, position=(3.0, 0, 0), clock_offset=77_000_000_000))
        self.problems: list[str] = []
        if self.a.init() != 0 or self.b.init() != 0:
            self.problems.append("the radios did not initialise")
        self.ra = self.a.radio()

    def now(self) -> int:
        return self.a.ts(self.lib.dw1000_sys_time)

    def send_at(self, payload: bytes, at: int) -> int:
        return self.lib.dw1000_py_radio_tx_start_at(self.ra, payload, len(payload), 0, at & TS_MASK)

    def listen(self) -> None:
        if self.lib.dw1000_rx_enable(self.b.dev, 0) != 0:
            self.problems.append("b cannot listen")

    def frames(self) -> list[bytes]:
        return [psdu[:-2] for sender, psdu, _ in self.air.frames if sender == "a"]

    def expect(self, ok: bool, what: str) -> None:
        if not ok:
            self.problems.append(what)

    def finish(self) -> list[str]:
        return self.problems + self.a.model.errors + self.b.model.errors + list(callback_errors)


def on_grid(ffi, lib) -> list[str]:  # type: ignore[no-untyped-def]
    """A time off the grid: the frame's RMARKER leaves at the grid point below it, exactly, and
    the TX stamp is that point plus TX_ANTD; the receiver gets the frame."""
    c = Case(ffi, lib, drift_ppm=17.0)
    c.listen()
    at = c.now() + 1000 * US + 0x1AB
    c.expect(c.send_at(b"on grid", at) == 0, "a delayed TX 1 ms ahead was refused")
    c.air.advance_us(800)  # its preamble starts 138 us before the RMARKER
    c.expect(c.frames() == [], "the frame left before its time")
    c.air.advance_us(1100)
    c.expect(c.frames() == [b"on grid"], f"frames on the air: {c.frames()}")
    c.expect(c.a.irq() == [lib.RADIO_EVENT_PACKET_SENT], "no PACKET_SENT")
    c.expect(c.b.irq() == [lib.RADIO_EVENT_PACKET_RECEIVED] and c.b.rx_frame() == b"on grid", "b got nothing")
    grid = at & TS_MASK & ~0x1FF
    if c.air.frames:
        rmarker = c.air.frames[-1][2] - c.a.model.phys_tx_delay
        c.expect(abs(c.a.model.device_time(rmarker) - grid) <= 1, "the RMARKER is not at the grid point")
    c.expect(c.a.tx_timestamp() == (grid + 16436) & TS_MASK, "the TX stamp is not the grid point + TX_ANTD")
    return c.finish()


def _refused(c: Case, what: str) -> None:
    c.expect(c.a.dev.count.late_tx == 1, f"{what}: late_tx = {c.a.dev.count.late_tx}")
    c.air.advance_us(LONG_US)
    c.expect(c.frames() == [], f"{what}: a frame went out anyway")
    c.expect(c.a.irq() == [], f"{what}: the radio signalled an event")
    c.expect(not c.a.model.status & HPDWARN, f"{what}: HPDWARN left set")


def too_close(ffi, lib) -> list[str]:  # type: ignore[no-untyped-def]
    """145 us ahead: the preamble (138.4 us) would start, but the transmitter's power-up and the
    SPI writes after the check do not fit. Refused: nothing is sent, ever."""
    c = Case(ffi, lib)
    c.listen()
    c.expect(c.send_at(b"close", c.now() + 145 * US) == lib.UWBLOC_ERR_TIMEOUT, "145 us ahead was not refused")
    _refused(c, "too close")
    return c.finish()


def past(ffi, lib) -> list[str]:  # type: ignore[no-untyped-def]
    c = Case(ffi, lib)
    c.listen()
    c.expect(c.send_at(b"past", c.now() - 100 * US) == lib.UWBLOC_ERR_TIMEOUT, "a time passed was not refused")
    _refused(c, "past")
    return c.finish()


def late_after_the_check(ffi, lib) -> list[str]:  # type: ignore[no-untyped-def]
    """The lead was fine when SYS_TIME was read, then the MCU was held up for 500 us before the
    command: the chip raises HPDWARN and would send 17 s later. The driver aborts (TRXOFF),
    reports it, and the radio sends the next frame normally."""
    c = Case(ffi, lib)
    c.listen()
    at = c.now() + 400 * US
    c.a.stall_after = (SYS_TIME, 500.0)  # the driver's own read of SYS_TIME, just before the command
    c.expect(c.send_at(b"stalled", at) == lib.UWBLOC_ERR_TIMEOUT, "HPDWARN was not reported")
    _refused(c, "HPDWARN")
    c.expect(c.send_at(b"next", c.now() + 600 * US) == 0, "the radio refused the next delayed TX")
    c.air.advance_us(1000)
    c.expect(c.frames() == [b"next"] and c.a.irq() == [lib.RADIO_EVENT_PACKET_SENT], "the next frame did not go")
    return c.finish()


def replaced_before_its_time(ffi, lib) -> list[str]:  # type: ignore[no-untyped-def]
    """A delayed frame still waiting when another is loaded (an engine giving up on a slot): the
    first is cancelled, only the second goes out."""
    c = Case(ffi, lib)
    c.listen()
    t = c.now()
    c.expect(c.send_at(b"first", t + 5000 * US) == 0, "the first delayed TX was refused")
    c.air.advance_us(100)
    c.expect(c.send_at(b"second", t + 1000 * US) == 0, "the second delayed TX was refused")
    c.air.advance_us(10_000)
    c.expect(c.frames() == [b"second"], f"frames on the air: {c.frames()}")
    return c.finish()


def while_listening(ffi, lib) -> list[str]:  # type: ignore[no-untyped-def]
    """A TDoA anchor listens between its packets: its receiver is switched off for the TX."""
    c = Case(ffi, lib)
    c.listen()
    c.expect(lib.dw1000_py_radio_rx_start(c.ra) == 0, "a cannot listen")
    c.expect(c.send_at(b"listened", c.now() + 300 * US) == 0, "refused while listening")
    c.air.advance_us(1000)
    c.expect(c.frames() == [b"listened"], f"frames on the air: {c.frames()}")
    return c.finish()


CASES: dict[str, Callable[..., list[str]]] = {f.__name__: f for f in (
    on_grid, too_close, past, late_after_the_check, replaced_before_its_time, while_listening)}


def all_problems(ffi, lib) -> list[str]:  # type: ignore[no-untyped-def]
    return [f"{name}: {p}" for name, case in CASES.items() for p in case(ffi, lib)]
