"""The simulated base station (seed 4.3.2): a radio node at ADDR_BASE_STATION running the C base
bridge, with the platform side of the firmware's main loop (firmware/anchor/src/main.c) around
it: the C serial framing in both directions, serial_status_request answered here,
serial_start_localize handed to the bridge, anything else refused with serial_error."""
from __future__ import annotations

from collections.abc import Callable

from uwbloc.core import ffi, lib
from uwbloc.core.engines import BaseBridge, LocalizeSettings, RadioEvent
from uwbloc.protocol import (ADDR_BASE_STATION, PAN_ID, BaseState, PROTO_VERSION, SPEC_HASH, ErrorCode, SerialError,
                             SerialStatus, SerialType)

from .arena import Arena
from .clock import WRAP, DeviceClock
from .medium import RadioNode


class SimBaseStation:
    """`write(bytes)` receives the framed bytes for the host; `receive(bytes)` takes the host's."""

    def __init__(self, arena: Arena, write: Callable[[bytes], None],
                 settings: LocalizeSettings = LocalizeSettings()) -> None:
        self.arena = arena
        self.write = write
        rng, model = arena.rng, arena.cfg.radio
        pos = arena.cfg.anchors.positions.mean(axis=0)  # the teacher's desk, somewhere in the room
        where = (float(pos[0]), float(pos[1]), float(pos[2]))
        clock = DeviceClock(rng.randrange(WRAP), rng.uniform(-model.clock_drift_ppm, model.clock_drift_ppm))
        delay = float(model.antenna_delay_ticks)  # the base station ranges nothing: delays do not matter
        self.node = RadioNode(arena.medium, "base station", ADDR_BASE_STATION, PAN_ID, clock, lambda t: where,
                              delay, delay)
        self.bridge = BaseBridge(self.node, settings, self._send, PAN_ID, ADDR_BASE_STATION)
        self.node.engine = self.bridge
        arena.medium.add(self.node)
        self.node.deliver(RadioEvent.INIT)
        self._rx = ffi.new("struct serial_frame_rx *")
        lib.serial_frame_rx_init(self._rx)
        self._msg = ffi.new("uint8_t[]", lib.SERIAL_FRAME_PAYLOAD_MAX)
        self._frame = ffi.new("uint8_t[]", lib.SERIAL_FRAME_MAX)

    @property
    def busy(self) -> bool:
        """A sequence is running: the arena has work until the bridge reports the end."""
        return self.bridge.state != 0 or bool(lib.localize_engine_active(ffi.addressof(self.bridge.ctx.token)))

    @property
    def serial_errors(self) -> int:
        s = self._rx.stats
        return int(s.garbage + s.crc + s.truncated + s.oversized + s.unknown_type)

    def _now_us(self) -> int:
        return round(self.arena.loop.now * 1e6)

    def _send(self, msg: bytes) -> int:
        """The bridge's sink (and the platform's own replies): frame with the C framing."""
        n = lib.serial_frame_encode(msg, len(msg), self._frame, lib.SERIAL_FRAME_MAX)
        if n < 0:
            return int(n)
        self.write(ffi.buffer(self._frame, n)[:])
        return 0

    def receive(self, data: bytes) -> None:
        for byte in data:
            n = lib.serial_frame_rx_push(self._rx, byte, self._msg, lib.SERIAL_FRAME_PAYLOAD_MAX)
            if n > 0:
                self._handle(ffi.buffer(self._msg, n)[:])

    def _handle(self, msg: bytes) -> None:
        kind = msg[0]
        if kind == SerialType.STATUS_REQUEST:
            self._send(SerialStatus(state=BaseState(self.bridge.state), proto_version=PROTO_VERSION,
                                    spec_hash=SPEC_HASH,
                                    uptime_ms=self._now_us() // 1000 & 0xFFFFFFFF,
                                    uwb_rx=self.node.frames_received & 0xFFFFFFFF,
                                    uwb_tx=self.node.frames_sent & 0xFFFFFFFF,
                                    serial_errors=self.serial_errors & 0xFFFFFFFF).encode())
            return
        if kind == SerialType.START_LOCALIZE:
            rc = self.bridge.start(msg, self._now_us())
            if rc == 0:
                # The request is not a radio event; this one lets the node arm the bridge's
                # deadline and hand its first transmission to the medium.
                self.node.deliver(RadioEvent.TIMEOUT)
                return
        else:
            rc = int(ErrorCode.TYPE)
        self._send(SerialError(code=rc, request_type=kind).encode())
