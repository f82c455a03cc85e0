"""The C DW1000 driver against the register model: initialisation, TX/RX, timestamps,
interrupt mapping, and that a wrong register address or header octet is caught."""
from __future__ import annotations

import pytest

from .dw1000_model import (CPLOCK, HPDWARN, REGISTER_FILES, RXFCG, RXPHE, RXRFTO, TICK_HZ,
                           TS_MASK, TXFRS, crc16_kermit)

EV_SENT, EV_RECEIVED, EV_RX_TIMEOUT, EV_RX_FAILED = 3, 2, 4, 5


def test_event_numbers_match_radio_h(core):  # type: ignore[no-untyped-def]
    _, lib = core
    assert (lib.RADIO_EVENT_PACKET_SENT, lib.RADIO_EVENT_PACKET_RECEIVED,
            lib.RADIO_EVENT_RX_TIMEOUT, lib.RADIO_EVENT_RX_FAILED) == (
        EV_SENT, EV_RECEIVED, EV_RX_TIMEOUT, EV_RX_FAILED)


def test_crc16_kermit_check_value() -> None:
    assert crc16_kermit(b"123456789") == 0x2189


def test_init_programs_the_loco_compatible_mode(radios) -> None:  # type: ignore[no-untyped-def]
    bus = radios()
    assert bus.init() == 0
    m = bus.model
    assert bus.dev.ready
    assert m.lde_loaded and m.pll_locked()
    assert m.get(0x1F) == (2 | 2 << 4 | 2 << 18 | 9 << 22 | 9 << 27)  # ch 2, PRF 64, code 9
    assert m.get(0x18) == 16436 and m.get(0x2E, 0x1804) == 16436  # TX_ANTD, LDE_RXANTD
    assert m.get(0x03) == (0xDECA << 16) | 0xFFFF
    sys_cfg = m.get(0x04)
    assert sys_cfg & (1 << 9) and sys_cfg & (1 << 12)  # IRQ active high, single RX buffer
    assert m.get(0x0E) & (TXFRS | RXFCG | RXPHE | RXRFTO) == TXFRS | RXFCG | RXPHE | RXRFTO
    # the values of User Manual 2.5.5 for 64 MHz PRF, 6.8 Mbps, preamble 128, channel 2
    assert m.get(0x23, 0x04) == 0x889B and m.get(0x23, 0x0C) == 0x2502A907
    assert m.get(0x27, 0x02) == 0x0001 and m.get(0x27, 0x04) == 0x008D
    assert m.get(0x27, 0x06) == 0x0020 and m.get(0x27, 0x08) == 0x313B006B
    assert m.get(0x27, 0x26) == 0x0028
    assert m.get(0x2E, 0x0806) == 0x6D and m.get(0x2E, 0x1806) == 0x0607
    assert m.get(0x2E, 0x2804) == 0x28F4  # LDE_REPC for code 9
    assert m.get(0x28, 0x0B) == 0xD8 and m.get(0x28, 0x0C) == 0x00045CA0
    assert m.get(0x2A, 0x0B) == 0xC2
    assert m.get(0x2B, 0x07) == 0x08400508 and m.get(0x2B, 0x0B) == 0x26
    assert m.get(0x2B, 0x0E) == 0x60 | 0x0B  # crystal trim from OTP word 0x1E
    assert m.get(0x1E) == 0x07274767  # smart TX power, channel 2, 64 MHz
    assert m.status & CPLOCK


def test_init_sequence_order(radios) -> None:  # type: ignore[no-untyped-def]
    """As Decawave's reference driver: reset, DEV_ID, crystal clock forced, PLL lock detect
    tuned, the OTP reads, the LDE load on the crystal clock, then CPLOCK, then fast SPI."""
    bus = radios()
    assert bus.init() == 0
    m = bus.model
    assert bus.resets == 1
    ev = m.events
    assert ev.index("reset") < ev.index("otp_read:0x4") < ev.index("lde_load") < ev.index("lde_loaded")
    assert "otp_read:0x1e" in ev and ev.count("cplock") == 1  # detected once PLLLDT was set
    first = m.log[0]
    assert (first.write, first.reg, first.header_len) == (False, 0x00, 1)  # DEV_ID first
    pmsc = [t.data for t in m.log if t.write and t.reg == 0x36 and t.sub == 0]
    assert pmsc[:3] == [bytes([0x01]), bytes([0x01, 0x03]), bytes([0x00, 0x02])]  # XTI, 0x0301, 0x0200
    writes = [(t.reg, t.sub) for t in m.log if t.write]
    otp_read = next(i for i, t in enumerate(m.log) if t.write and t.reg == 0x2D and t.sub == 0x06)
    assert writes.index((0x36, 0)) < writes.index((0x24, 0))  # crystal forced, then EC_CTRL
    assert [t for t in m.log[:otp_read] if t.write and t.reg == 0x24] != []  # PLLLDT before the OTP and the wait
    assert m.get(0x24, 0) & 0x4  # EC_CTRL PLLLDT


def test_cplock_is_latched_and_cleared_by_writing_one(radios) -> None:  # type: ignore[no-untyped-def]
    bus = radios()
    assert bus.init() == 0
    m, lib = bus.model, bus.lib
    assert m.status & CPLOCK
    assert lib.dw1000_reg_write(bus.dev, 0x0F, 0, bytes([CPLOCK, 0, 0, 0]), 4) == 0
    m.air.advance_us(1000)
    m.transfer(bytes([0x0F, 0, 0, 0, 0, 0]))  # the PLL stays locked, the event does not come back
    assert not m.status & CPLOCK
    assert lib.dw1000_reg_write(bus.dev, 0x0F, 0, bytes([0x00, 0, 0, 0]), 4) == 0  # writing 0 changes nothing
    assert not m.status & CPLOCK


def test_without_the_lock_detect_tuning_bit_cplock_never_comes(radios, core) -> None:  # type: ignore[no-untyped-def]
    """The model's worst case of an untuned detector: what a driver without PLLLDT would wait for."""
    _, lib = core
    bus = radios()
    m = bus.model
    m.air.advance_us(5000)
    m.transfer(bytes([0x0F, 0, 0, 0, 0, 0]))
    assert not m.status & CPLOCK and m.pll_locked()
    m.transfer(bytes([0x80 | 0x40 | 0x24, 0x00, 0x04]))  # EC_CTRL = PLLLDT
    m.transfer(bytes([0x0F, 0, 0, 0, 0, 0]))
    assert m.status & CPLOCK


def test_otp_read_on_the_pll_clock_is_refused_by_the_model(radios) -> None:  # type: ignore[no-untyped-def]
    bus = radios()
    assert bus.init() == 0  # the clocks are automatic again: the system runs on the PLL
    m = bus.model
    m.transfer(bytes([0xC0 | 0x2D, 0x04, 0x1E, 0x00]))  # OTP_ADDR
    m.transfer(bytes([0xC0 | 0x2D, 0x06, 0x03, 0x00]))  # OTPRDEN | OTPREAD
    assert any("OTP read on the PLL clock" in e for e in m.errors)
    m.errors.clear()


def test_rx_enable_while_listening_is_refused_by_the_model(radios) -> None:  # type: ignore[no-untyped-def]
    bus = radios()
    assert bus.init() == 0
    lib = bus.lib
    assert lib.dw1000_rx_enable(bus.dev, 0) == 0
    assert lib.dw1000_rx_enable(bus.dev, 0) == 0
    assert any("already on" in e for e in bus.model.errors)
    bus.model.errors.clear()
    assert lib.dw1000_trx_off(bus.dev) == 0 and lib.dw1000_rx_enable(bus.dev, 0) == 0  # off, then on
    assert bus.model.errors == []


def test_init_with_soft_reset(radios) -> None:  # type: ignore[no-untyped-def]
    bus = radios()
    assert bus.init(hard_reset=False) == 0
    assert "soft_reset" in bus.model.events and bus.resets == 0
    assert bus.dev.ready


@pytest.mark.parametrize("dev_id", [0x00000000, 0xFFFFFFFF, 0xDECA0131])
def test_wrong_device_id_is_a_hardware_error(radios, core, dev_id) -> None:  # type: ignore[no-untyped-def]
    _, lib = core
    bus = radios(dev_id=dev_id)
    assert bus.init() == lib.UWBLOC_ERR_HW
    assert not bus.dev.ready
    assert bus.lib.dw1000_tx_start(bus.dev, b"x", 1, 0) == lib.UWBLOC_ERR_STATE


def test_spi_error_during_init_is_reported(radios, core) -> None:  # type: ignore[no-untyped-def]
    _, lib = core
    bus = radios()
    bus.fail_transactions = 1
    assert bus.init() == lib.UWBLOC_ERR_RADIO
    assert bus.dev.count.spi_errors == 1 and not bus.dev.ready


def test_invalid_channel_or_code_refused(radios, core) -> None:  # type: ignore[no-untyped-def]
    _, lib = core
    bus = radios()
    assert bus.init(bus.config(channel=6)) == lib.UWBLOC_ERR_RANGE
    assert bus.init(bus.config(channel=2, preamble_code=17)) == lib.UWBLOC_ERR_RANGE
    assert bus.init(bus.config(channel=7, preamble_code=18)) == 0
    assert bus.model.get(0x2E, 0x2804) == 0x35C2 and bus.model.get(0x28, 0x0B) == 0xBC


@pytest.mark.parametrize("sub,expected", [
    (0x0000, bytes([0x2E])),
    (0x0005, bytes([0x6E, 0x05])),
    (0x007F, bytes([0x6E, 0x7F])),
    (0x0080, bytes([0x6E, 0x80, 0x01])),
    (0x1804, bytes([0x6E, 0x84, 0x30])),
    (0x7FFF, bytes([0x6E, 0xFF, 0xFF])),
])
def test_header_encoding(core, sub, expected) -> None:  # type: ignore[no-untyped-def]
    ffi, lib = core
    hdr = ffi.new("uint8_t[3]")
    n = lib.dw1000_header_encode(hdr, False, 0x2E, sub)
    assert bytes(ffi.buffer(hdr, n)) == expected
    n = lib.dw1000_header_encode(hdr, True, 0x2E, sub)
    assert bytes(ffi.buffer(hdr, n)) == bytes([expected[0] | 0x80]) + expected[1:]


def _pair(radios, distance_m: float = 3.0, **kw):  # type: ignore[no-untyped-def]
    a = radios("a", position=(0.0, 0.0, 0.0), **kw)
    b = radios("b", position=(distance_m, 0.0, 0.0), clock_offset=123_456_789_012)
    assert a.init() == 0 and b.init() == 0
    return a, b


def _run_until_irq(bus, limit_us: float = 5000) -> None:  # type: ignore[no-untyped-def]
    air = bus.model.air
    end = air.now + round(limit_us * 1e-6 * TICK_HZ)
    while not bus.model.irq_line:
        nxt = air.next_event()
        if nxt is None or nxt > end:
            raise AssertionError("no interrupt")
        air.run_until(nxt)


def test_tx_rx_frame_and_interrupt_mapping(radios) -> None:  # type: ignore[no-untyped-def]
    a, b = _pair(radios)
    lib = a.lib
    assert lib.dw1000_rx_enable(b.dev, 0) == 0
    frame = bytes(range(1, 20))
    assert lib.dw1000_tx_start(a.dev, frame, len(frame), 0) == 0
    assert a.model.get(0x08) & 0x3FF == len(frame) + 2  # TFLEN includes the FCS
    _run_until_irq(a)
    assert a.irq() == [EV_SENT]
    assert not a.model.irq_line
    _run_until_irq(b)
    assert b.irq() == [EV_RECEIVED]
    assert b.rx_frame() == frame
    assert b.model.get(0x10) & 0x3FF == len(frame) + 2
    assert a.dev.count.tx_frames == 1 and b.dev.count.rx_frames == 1


def test_timestamps_are_40_bit_and_antenna_delay_compensated(radios) -> None:  # type: ignore[no-untyped-def]
    d = 7.5
    a, b = _pair(radios, distance_m=d)
    lib = a.lib
    lib.dw1000_rx_enable(b.dev, 0)
    lib.dw1000_tx_start(a.dev, b"ping", 4, 0)
    _run_until_irq(a)
    a.irq()
    _run_until_irq(b)
    b.irq()
    tx, rx = a.tx_timestamp(), b.rx_timestamp()
    assert 0 <= tx <= TS_MASK and 0 <= rx <= TS_MASK
    # raw stamps carry the physical antenna delays; the registers remove them
    raw_tx = a.model.get(0x17, 5, 5)
    raw_rx = b.model.get(0x15, 9, 5)
    assert tx == (raw_tx + 16436) & TS_MASK
    assert rx == (raw_rx - 16436) & TS_MASK
    # b's clock = a's + offset: what is left of rx - tx is the time of flight
    tof = (rx - tx - 123_456_789_012) % (1 << 40)
    expected = d / 299_702_547 * TICK_HZ
    assert abs(tof - expected) <= 2


def test_rx_timestamp_wraps_at_40_bits(radios) -> None:  # type: ignore[no-untyped-def]
    a = radios("a")
    b = radios("b", position=(1.0, 0, 0), clock_offset=(1 << 40) - 2000)  # wraps within 32 ns
    assert a.init() == 0 and b.init() == 0
    a.lib.dw1000_rx_enable(b.dev, 0)
    a.lib.dw1000_tx_start(a.dev, b"x" * 10, 10, 0)
    _run_until_irq(b)
    b.irq()
    assert b.rx_timestamp() < (1 << 40)


def test_rx_after_tx_uses_wait4resp(radios) -> None:  # type: ignore[no-untyped-def]
    a, b = _pair(radios)
    lib = a.lib
    lib.dw1000_rx_enable(b.dev, 0)
    assert lib.dw1000_tx_start(a.dev, b"req", 3, lib.RADIO_TX_RX_AFTER) == 0
    ctrl = [t for t in a.model.log if t.write and t.reg == 0x0D][-1]
    assert int.from_bytes(ctrl.data, "little") == 0x82  # TXSTRT | WAIT4RESP
    _run_until_irq(b)
    assert b.irq() == [EV_RECEIVED]
    assert lib.dw1000_tx_start(b.dev, b"answer", 6, 0) == 0
    _run_until_irq(b)
    # a's receiver came on by itself after its frame: it hears the answer
    air = a.model.air
    air.run_until(air.now + round(1e-3 * TICK_HZ))
    assert a.irq() == [EV_SENT, EV_RECEIVED]  # sent reported first
    assert a.rx_frame() == b"answer"


def test_bad_fcs_and_phy_error_map_to_rx_failed(radios) -> None:  # type: ignore[no-untyped-def]
    b = radios()
    assert b.init() == 0
    lib = b.lib
    for kw in ({"fcs_ok": False}, {"phy_error": True}):
        assert lib.dw1000_rx_enable(b.dev, 0) == 0
        b.model.inject(b"\x41\x88\x01broken", after_us=10, **kw)
        _run_until_irq(b)
        assert b.irq() == [EV_RX_FAILED]
        assert "rx_reset" in b.model.events  # receiver reset after the error
        b.model.events.clear()
    assert b.dev.count.rx_errors == 2


def test_rx_timeout(radios) -> None:  # type: ignore[no-untyped-def]
    b = radios()
    assert b.init() == 0
    air = b.model.air
    t0 = air.now
    assert b.lib.dw1000_rx_enable(b.dev, 500) == 0
    assert b.model.get(0x0C) == (500 * 39 + 39) // 40  # 1.026 us units, rounded up
    assert b.model.get(0x04) & (1 << 28)  # RXWTOE
    _run_until_irq(b)
    assert (air.now - t0) * 1e6 / TICK_HZ >= 500
    assert b.irq() == [EV_RX_TIMEOUT]
    # without a timeout the receiver waits for ever and RXWTOE is cleared again
    assert b.lib.dw1000_rx_enable(b.dev, 0) == 0
    assert not b.model.get(0x04) & (1 << 28)


def test_injected_frame_received(radios) -> None:  # type: ignore[no-untyped-def]
    b = radios()
    assert b.init() == 0
    b.lib.dw1000_rx_enable(b.dev, 0)
    rmarker = b.model.inject(b"hello uwb", after_us=20)
    _run_until_irq(b)
    assert b.irq() == [EV_RECEIVED]
    assert b.rx_frame() == b"hello uwb"
    expected = (b.model.device_time(rmarker + 16436) - 16436) & TS_MASK
    assert b.rx_timestamp() == expected


def test_rx_read_refuses_small_buffer(radios, core) -> None:  # type: ignore[no-untyped-def]
    ffi, lib = core
    b = radios()
    assert b.init() == 0
    lib.dw1000_rx_enable(b.dev, 0)
    b.model.inject(b"0123456789", after_us=5)
    _run_until_irq(b)
    b.irq()
    buf = ffi.new("uint8_t[]", 4)
    assert lib.dw1000_rx_read(b.dev, buf, 4) == lib.UWBLOC_ERR_NOSPACE


def test_delayed_tx_lands_on_the_512_tick_grid(radios) -> None:  # type: ignore[no-untyped-def]
    a, b = _pair(radios)
    ffi, lib = a.ffi, a.lib
    now = a.ts(lib.dw1000_sys_time)
    assert now & 0x1FF == 0
    at = (now + round(500e-6 * TICK_HZ) + 0x1AB) & TS_MASK  # low bits set on purpose
    stamp = ffi.new("uwb_ts *")
    lib.dw1000_rx_enable(b.dev, 0)
    assert lib.dw1000_tx_start_delayed(a.dev, b"late", 4, 0, at, stamp) == 0
    _run_until_irq(a)
    assert a.irq() == [EV_SENT]
    assert a.tx_timestamp() == ((at & ~0x1FF) + 16436) & TS_MASK == stamp[0]


def test_delayed_tx_in_the_past_is_refused(radios, core) -> None:  # type: ignore[no-untyped-def]
    _, lib = core
    a = radios()
    assert a.init() == 0
    now = a.ts(lib.dw1000_sys_time)
    assert lib.dw1000_tx_start_delayed(a.dev, b"x", 1, 0, (now - 100_000) & TS_MASK,
                                       a.ffi.NULL) == lib.UWBLOC_ERR_TIMEOUT
    assert a.dev.count.late_tx == 1
    assert not a.model.status & HPDWARN
    assert a.model.frames_sent == 0


def test_tx_while_listening_turns_the_receiver_off_first(radios) -> None:  # type: ignore[no-untyped-def]
    a = radios()
    assert a.init() == 0
    lib = a.lib
    assert lib.dw1000_rx_enable(a.dev, 0) == 0
    assert lib.dw1000_tx_start(a.dev, b"x", 1, 0) == 0  # the model refuses TXSTRT in RX
    assert "trxoff" in a.model.events


def test_frame_size_limits(radios, core) -> None:  # type: ignore[no-untyped-def]
    _, lib = core
    a = radios()
    assert a.init() == 0
    assert lib.dw1000_tx_start(a.dev, b"\0" * 126, 126, 0) == lib.UWBLOC_ERR_RANGE
    assert lib.dw1000_tx_start(a.dev, b"\0" * 125, 125, 0) == 0


def test_radio_ops_table_drives_the_chip(radios, core) -> None:  # type: ignore[no-untyped-def]
    ffi, lib = core
    a, b = _pair(radios)
    ra, rb = a.radio(), b.radio()
    # one read-only table for every device; user is the device
    assert ra.ops == rb.ops and ra.user == a.dev and rb.user == b.dev
    assert lib.dw1000_py_radio_rx_start(rb) == 0
    assert lib.dw1000_py_radio_tx_start(ra, b"via ops", 7, 0) == 0
    _run_until_irq(b)
    assert b.irq() == [EV_RECEIVED]
    buf = ffi.new("uint8_t[]", 32)
    n = lib.dw1000_py_radio_rx_read(rb, buf, 32)
    assert bytes(ffi.buffer(buf, n)) == b"via ops"
    a.irq()
    ts = ffi.new("uwb_ts *")
    assert lib.dw1000_py_radio_tx_timestamp(ra, ts) == 0 and ts[0] == a.tx_timestamp() != 0
    assert lib.dw1000_py_radio_rx_timestamp(rb, ts) == 0 and ts[0] == b.rx_timestamp() != 0
    assert lib.dw1000_py_radio_rx_start(rb) == 0
    assert lib.dw1000_py_radio_trx_off(rb) == 0
    assert not b.model.rx_enabled
    b.fail_transactions = 1  # every op reports a failed SPI transaction
    assert lib.dw1000_py_radio_rx_timestamp(rb, ts) == lib.UWBLOC_ERR_RADIO
    b.fail_transactions = 1
    assert lib.dw1000_py_radio_trx_off(rb) == lib.UWBLOC_ERR_RADIO
    b.fail_transactions = 1
    assert lib.dw1000_py_radio_rx_start(rb) == lib.UWBLOC_ERR_RADIO


def test_a_device_initialised_again_keeps_its_radio(radios, core) -> None:  # type: ignore[no-untyped-def]
    """dw1000_init() clears the device struct (the anchor retries it after a failure): the ops
    table an engine holds must survive that, so it cannot live in the struct."""
    ffi, lib = core
    a, b = _pair(radios)
    ra = a.radio()
    assert a.init() == 0  # again, as radio_start() does after a failed attempt
    assert lib.dw1000_py_radio_rx_start(b.radio()) == 0
    assert lib.dw1000_py_radio_tx_start(ra, b"again", 5, 0) == 0
    _run_until_irq(b)
    assert b.irq() == [EV_RECEIVED] and b.rx_frame() == b"again"


def test_two_radios_keep_separate_state(radios) -> None:  # type: ignore[no-untyped-def]
    a = radios("a")
    b = radios("b", position=(1, 0, 0))
    assert a.init(a.config(short_addr=1)) == 0
    assert b.init(b.config(short_addr=2, tx_antenna_delay=100)) == 0
    assert a.model.get(0x03) & 0xFFFF == 1 and b.model.get(0x03) & 0xFFFF == 2
    assert a.model.get(0x18) == 16436 and b.model.get(0x18) == 100


# --- the model catches wrong addresses and headers


def test_model_rejects_unknown_register_file(radios, core) -> None:  # type: ignore[no-untyped-def]
    _, lib = core
    a = radios()
    assert a.init() == 0
    assert lib.dw1000_reg_write(a.dev, 0x05, 0, b"\0", 1) == 0  # 0x05 is reserved
    assert any("unknown or reserved register file 0x05" in e for e in a.model.errors)
    a.model.errors.clear()


def test_model_rejects_misaligned_sub_register(radios, core) -> None:  # type: ignore[no-untyped-def]
    _, lib = core
    a = radios()
    assert a.init() == 0
    lib.dw1000_reg_write(a.dev, 0x2E, 0x1805, b"\0\0", 2)  # LDE_RXANTD is at 0x1804
    lib.dw1000_reg_write(a.dev, 0x00, 0, b"\0", 1)          # DEV_ID is read-only
    lib.dw1000_reg_read(a.dev, 0x18, 1, a.ffi.new("uint8_t[]", 2), 2)  # TX_ANTD is 2 octets
    assert len(a.model.errors) == 3
    a.model.errors.clear()


def test_model_rejects_a_header_octet_that_disagrees(radios) -> None:  # type: ignore[no-untyped-def]
    """A driver that forgot the extended-address bit: the model parses a 2-octet header
    where the driver sent 3, and the access lands on the wrong sub-register."""
    m = radios().model
    m.transfer(bytes([0xEE, 0x04, 0x30, 0x34, 0x40]), claimed_header_len=3)
    assert any("header says 2 octets" in e for e in m.errors)
    assert any("does not lie within one sub-register" in e for e in m.errors)
    m.errors.clear()


def test_model_register_map_matches_the_manual_for_the_driver_files() -> None:
    lengths = {0x00: 4, 0x03: 4, 0x04: 4, 0x06: 5, 0x08: 5, 0x09: 1024, 0x0A: 5, 0x0C: 2, 0x0D: 4,
               0x0E: 4, 0x0F: 5, 0x10: 4, 0x11: 1024, 0x15: 14, 0x17: 10, 0x18: 2, 0x1E: 4, 0x1F: 4}
    for reg, n in lengths.items():
        assert REGISTER_FILES[reg].length == n, REGISTER_FILES[reg].name


def test_model_rejects_fast_spi_before_the_pll_runs(radios) -> None:  # type: ignore[no-untyped-def]
    m = radios().model
    m.set_spi_speed(20_000_000)
    m.transfer(bytes([0x00, 0, 0, 0, 0]))  # DEV_ID read, straight after reset (INIT state)
    assert any("crystal clock" in e for e in m.errors)
    m.errors.clear()


def test_model_rejects_receiver_without_lde_microcode(radios) -> None:  # type: ignore[no-untyped-def]
    bus = radios()
    assert bus.init() == 0
    bus.model.lde_loaded = False  # as if the LDELOAD step had been skipped
    bus.lib.dw1000_rx_enable(bus.dev, 0)
    assert any("LDE microcode" in e for e in bus.model.errors)
    bus.model.errors.clear()


def test_radios_on_different_preamble_codes_do_not_hear_each_other(radios) -> None:  # type: ignore[no-untyped-def]
    a = radios("a")
    b = radios("b", position=(1, 0, 0))
    assert a.init() == 0 and b.init(b.config(preamble_code=10)) == 0
    b.lib.dw1000_rx_enable(b.dev, 0)
    b.lib.dw1000_tx_start(a.dev, b"hello", 5, 0)
    a.model.air.advance_us(2000)
    assert a.irq() == [EV_SENT] and b.irq() == []
