"""Wires the C DW1000 driver (through cffi) to the Python register model: the SPI ops of
dw1000_glue.c call back into a `Bus`, which hands each transaction to its model octet by
octet, the way the platform's SPI peripheral would hand it to the chip.

The callbacks are registered per cffi module (`install`), so a test can build a variant of the
core (a mutated register map) into another module and drive it the same way.
"""
from __future__ import annotations

from .dw1000_model import Dw1000Model

SLOW_HZ, FAST_HZ = 2_000_000, 20_000_000

# For cffi modules built by the tests from a subset of the core (dw1000.c without the engines):
# the few core types dw1000_cdef.h refers to, otherwise declared by core_cdef.h.
PRELUDE = """
typedef uint64_t uwb_ts;
enum radio_event { RADIO_EVENT_INIT, RADIO_EVENT_TIMEOUT, RADIO_EVENT_PACKET_RECEIVED,
    RADIO_EVENT_PACKET_SENT, RADIO_EVENT_RX_TIMEOUT, RADIO_EVENT_RX_FAILED, ... };
enum radio_tx_flags { RADIO_TX_RX_AFTER, ... };
enum uwbloc_error { UWBLOC_OK, UWBLOC_ERR_RANGE, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_ARG,
    UWBLOC_ERR_STATE, UWBLOC_ERR_RADIO, UWBLOC_ERR_TIMEOUT, UWBLOC_ERR_HW, ... };
struct radio_ops { ...; };
struct radio { const struct radio_ops *ops; void *user; };
"""

_installed: set[int] = set()
callback_errors: list[str] = []  # exceptions raised inside SPI callbacks


def install(ffi) -> None:  # type: ignore[no-untyped-def]
    """Register the extern "Python" SPI callbacks of one cffi module."""
    if id(ffi) in _installed:
        return
    _installed.add(id(ffi))

    def onerror(exc, value, tb):  # type: ignore[no-untyped-def]
        # An exception cannot cross the C driver: record it so the test fails on it.
        callback_errors.append(f"{exc.__name__}: {value}")

    @ffi.def_extern(name="dw1000_py_spi_read", error=-10, onerror=onerror)
    def _read(user, header, hlen, data, length):  # type: ignore[no-untyped-def]
        bus = ffi.from_handle(user)
        return bus.read(bytes(ffi.buffer(header, hlen)), data, length)

    @ffi.def_extern(name="dw1000_py_spi_write", error=-10, onerror=onerror)
    def _write(user, header, hlen, data, length):  # type: ignore[no-untyped-def]
        bus = ffi.from_handle(user)
        return bus.write(bytes(ffi.buffer(header, hlen)),
                         bytes(ffi.buffer(data, length)) if length else b"")

    @ffi.def_extern(name="dw1000_py_set_speed", onerror=onerror)
    def _speed(user, speed):  # type: ignore[no-untyped-def]
        bus = ffi.from_handle(user)
        bus.model.set_spi_speed(bus.fast_hz if speed else SLOW_HZ)

    @ffi.def_extern(name="dw1000_py_reset", onerror=onerror)
    def _reset(user):  # type: ignore[no-untyped-def]
        bus = ffi.from_handle(user)
        bus.resets += 1
        bus.model.hard_reset()

    @ffi.def_extern(name="dw1000_py_delay_us", onerror=onerror)
    def _delay(user, us):  # type: ignore[no-untyped-def]
        bus = ffi.from_handle(user)
        bus.delayed_us += us
        bus.model.air.advance_us(us)


class Bus:
    """One DW1000 as a platform sees it: an SPI bus, a reset line, a delay, and the driver's
    struct dw1000_dev."""

    def __init__(self, ffi, lib, model: Dw1000Model) -> None:  # type: ignore[no-untyped-def]
        install(ffi)
        self.ffi, self.lib, self.model = ffi, lib, model
        self.handle = ffi.new_handle(self)
        self.dev = ffi.new("struct dw1000_dev *")
        self.resets = 0
        self.delayed_us = 0
        self.fail_transactions = 0  # > 0: the next n transactions report an SPI error
        self.fast_hz = FAST_HZ      # the platform's SPI clock once the PLL runs
        # Time on the SPI bus: off, every transaction is instantaneous on the air's clock; on,
        # it takes its octets at the SPI clock plus the platform's per-transaction overhead, and
        # the chip (and the air) run meanwhile, as they do on a board.
        self.spi_timing = False
        self.transaction_overhead_us = 1.0
        self.spi_busy_us = 0.0
        self.stall_after: tuple[int, float] | None = None  # (register file, us): once, after it

    def _spent(self, header: bytes, octets: int) -> None:
        us = 0.0
        if self.spi_timing:
            us = octets * 8 * 1e6 / self.model.spi_hz + self.transaction_overhead_us
        if self.stall_after is not None and header[0] & 0x3F == self.stall_after[0]:
            us += self.stall_after[1]  # the MCU was held up (an interrupt, another task)
            self.stall_after = None
        if us > 0:
            self.spi_busy_us += us
            self.model.air.advance_us(us)

    # SPI callbacks
    def read(self, header: bytes, data, length: int) -> int:  # type: ignore[no-untyped-def]
        if self.fail_transactions > 0:
            self.fail_transactions -= 1
            return self.lib.UWBLOC_ERR_RADIO
        miso = self.model.transfer(header + bytes(length), len(header))
        self.ffi.memmove(data, miso[len(header):], length)
        self._spent(header, len(header) + length)
        return 0

    def write(self, header: bytes, payload: bytes) -> int:
        if self.fail_transactions > 0:
            self.fail_transactions -= 1
            return self.lib.UWBLOC_ERR_RADIO
        self.model.transfer(header + payload, len(header))
        self._spent(header, len(header) + len(payload))
        return 0

    # driver
    def config(self, **overrides: int) -> object:
        cfg = self.ffi.new("struct dw1000_config *")
        self.lib.dw1000_config_default(cfg)
        for k, v in overrides.items():
            setattr(cfg, k, v)
        return cfg

    def init(self, cfg=None, *, hard_reset: bool = True) -> int:  # type: ignore[no-untyped-def]
        ops = self.lib.dw1000_py_spi_ops(1 if hard_reset else 0)
        return self.lib.dw1000_init(self.dev, ops, self.handle, cfg or self.config())

    def radio(self):  # type: ignore[no-untyped-def]
        return self.lib.dw1000_radio(self.dev)

    def irq(self) -> list[int]:
        """Service the IRQ line as the platform's handler does: events until none is left."""
        ev = self.ffi.new("enum radio_event *")
        out = []
        while True:
            rc = self.lib.dw1000_irq_handle(self.dev, ev)
            if rc < 0:
                raise AssertionError(f"dw1000_irq_handle failed: {rc}")
            if rc == 0:
                return out
            out.append(int(ev[0]))

    def ts(self, fn) -> int:  # type: ignore[no-untyped-def]
        out = self.ffi.new("uwb_ts *")
        rc = fn(self.dev, out)
        if rc < 0:
            raise AssertionError(f"timestamp read failed: {rc}")
        return int(out[0])

    def tx_timestamp(self) -> int:
        return self.ts(self.lib.dw1000_tx_timestamp)

    def rx_timestamp(self) -> int:
        return self.ts(self.lib.dw1000_rx_timestamp)

    def rx_frame(self, cap: int = 127) -> bytes:
        buf = self.ffi.new("uint8_t[]", cap)
        n = self.lib.dw1000_rx_read(self.dev, buf, cap)
        if n < 0:
            raise AssertionError(f"dw1000_rx_read failed: {n}")
        return bytes(self.ffi.buffer(buf, n))

