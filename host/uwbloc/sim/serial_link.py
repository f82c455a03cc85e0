"""A pseudo-terminal whose far end is the simulated base station (`uwbloc calibrate --sim`).

`SimSerialPort.path` is a serial device like /dev/ttyACM0: the host opens it with pyserial and
speaks the serial protocol through the real code path. Behind it a thread owns the arena (the
anchors without a Crazyflie, plus the base station): it feeds the host's bytes to the base
station and runs the arena in simulated time while a sequence is under way. Simulated time does
not pass while the room is idle, so `sim_time_s` counts the calibration itself.

`SerialFaults` corrupts the base station -> host stream frame by frame (inserted garbage,
flipped bits, frames cut short) to exercise the host's resynchronisation.
"""
from __future__ import annotations

import os
import random
import select
import threading
import tty
from collections.abc import Callable
from dataclasses import dataclass

from uwbloc.protocol import SPEED_OF_LIGHT_MPS, TICK_HZ

from .arena import Arena, ArenaConfig
from .base_station import SimBaseStation

_IDLE_POLL_S = 0.02   # wall-clock wait for host bytes while the room is idle
_STEP_S = 0.002       # simulated time run between two looks at the serial port


@dataclass(frozen=True)
class SerialFaults:
    garbage_prob: float = 0.0  # per frame: 1-8 random bytes inserted before it
    flip_prob: float = 0.0     # per frame: one random bit flipped
    cut_prob: float = 0.0      # per frame: cut at a random byte, its tail and terminator lost
    seed: int = 0

    @property
    def any(self) -> bool:
        return self.garbage_prob > 0 or self.flip_prob > 0 or self.cut_prob > 0


class _Corrupter:
    def __init__(self, faults: SerialFaults) -> None:
        self.f = faults
        self.rng = random.Random(faults.seed)
        self.counts = {"garbage": 0, "flipped": 0, "cut": 0}

    def __call__(self, frame: bytes) -> bytes:
        f, rng = self.f, self.rng
        out = bytearray(frame)
        if rng.random() < f.flip_prob:
            bit = rng.randrange(8 * len(out))
            out[bit // 8] ^= 1 << (bit % 8)
            self.counts["flipped"] += 1
        if rng.random() < f.cut_prob:
            del out[rng.randrange(1, len(out)):]
            self.counts["cut"] += 1
        if rng.random() < f.garbage_prob:
            out[:0] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 8)))
            self.counts["garbage"] += 1
        return bytes(out)


class SimSerialPort:
    """`to_host` / `to_base`: optional functions applied to every frame for the host and every
    chunk of bytes for the base station (tests tamper with the line through them)."""

    def __init__(self, cfg: ArenaConfig, faults: SerialFaults = SerialFaults(),
                 to_host: Callable[[bytes], bytes] | None = None,
                 to_base: Callable[[bytes], bytes] | None = None) -> None:
        self.arena = Arena(cfg, crazyflie=False)
        self._out = bytearray()
        self._faults = _Corrupter(faults) if faults.any else None
        self._to_host = to_host
        self._to_base = to_base
        self.station = SimBaseStation(self.arena, self._queue)
        self._master, slave = os.openpty()
        tty.setraw(slave)  # no echo, no line discipline: bytes are bytes
        self.path = os.ttyname(slave)
        self._slave = slave  # kept open so the pty lives until close(), whoever opens it
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="sim base station", daemon=True)
        self.error: BaseException | None = None

    @property
    def sim_time_s(self) -> float:
        return self.arena.now

    def true_offsets_m(self) -> dict[int, float]:
        """Each anchor's true range offset: half its TX + RX antenna-delay error, in metres of
        flight (what the calibration estimates; the anchors subtract the nominal delays)."""
        nominal_s = 2 * self.arena.cfg.radio.antenna_delay_ticks / TICK_HZ
        return {a: (n.tx_delay_s + n.rx_delay_s - nominal_s) / 2 * SPEED_OF_LIGHT_MPS
                for a, n in self.arena.anchors.items()}

    @property
    def corrupted(self) -> dict[str, int]:
        """How many frames SerialFaults garbled, by kind."""
        return dict(self._faults.counts) if self._faults is not None else {}

    def _queue(self, frame: bytes) -> None:
        if self._faults is not None:
            frame = self._faults(frame)
        if self._to_host is not None:
            frame = self._to_host(frame)
        self._out += frame

    def __enter__(self) -> SimSerialPort:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=5)
        for fd in (self._master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass
        self._master = self._slave = -1

    def _flush(self) -> None:
        while self._out and not self._stop.is_set():
            _, writable, _ = select.select([], [self._master], [], _IDLE_POLL_S)
            if writable:  # a full pty blocks the room until the host reads: backpressure
                n = os.write(self._master, self._out)
                del self._out[:n]

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                busy = self.station.busy
                readable, _, _ = select.select([self._master], [], [], 0.0 if busy else _IDLE_POLL_S)
                if readable:
                    data = os.read(self._master, 4096)
                    self.station.receive(self._to_base(data) if self._to_base is not None else data)
                if self.station.busy:
                    self.arena.run_until(self.arena.now + _STEP_S)
                self._flush()
        except OSError:  # the pty went away under us: close() is on its way
            pass
        except Exception as e:  # a bug in the simulation: the host sees silence; the caller checks `error`
            self.error = e
