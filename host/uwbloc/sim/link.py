"""The simulated Crazyradio link: the host's `Transport` into an in-process arena, to one of
its Crazyflies (each has a link of its own, as each real one has its radio address).

Each app-channel packet crosses the link after `latency_ms` (+ exponential jitter) and is lost
with probability `loss_prob`, both ways. `SimTransport` lives in simulated time (sleeping runs
the arena), which is how `uwbloc sim` runs faster than real time; `RealtimeSimTransport` keeps
the arena in step with the wall clock, for `uwbloc run --uri sim://`.
"""
from __future__ import annotations

import random
from collections.abc import Callable
from dataclasses import dataclass

from uwbloc.link.clock import MonotonicClock
from uwbloc.link.transport import MAX_PACKET, Clock, LinkError, Transport

from .arena import Arena, SimCrazyflie


@dataclass(frozen=True)
class LinkModel:
    latency_ms: float = 0.5
    jitter_ms: float = 0.2
    loss_prob: float = 0.01


class ArenaClock:
    """Simulated time: sleeping advances the arena."""

    def __init__(self, arena: Arena) -> None:
        self.arena = arena

    def now(self) -> float:
        return self.arena.now

    def sleep_until(self, t: float) -> None:
        self.arena.run_until(t)


class SimTransport(Transport):
    uri = "sim://"

    def __init__(self, arena: Arena, model: LinkModel = LinkModel(), seed: int = 0,
                 crazyflie: SimCrazyflie | None = None) -> None:
        self.arena, self.model = arena, model
        self.crazyflie = crazyflie if crazyflie is not None else arena.crazyflie
        self.rng = random.Random(seed)
        self._clock: Clock = ArenaClock(arena)
        self._open = False
        self._reply: bytes | None = None
        self._accept: Callable[[bytes], bool] | None = None
        self.sent = self.lost = 0

    @property
    def clock(self) -> Clock:
        return self._clock

    def open(self) -> None:
        self._open = True

    def arena_time(self, t: float) -> float:
        """The arena's time at time t of this link's clock (for pairing poses with truth)."""
        return t

    def close(self) -> None:
        self._open = False

    def _delay(self) -> float:
        return (self.model.latency_ms + self.rng.expovariate(1.0 / self.model.jitter_ms)) * 1e-3 \
            if self.model.jitter_ms > 0 else self.model.latency_ms * 1e-3

    def _lose(self) -> bool:
        lost = self.rng.random() < self.model.loss_prob
        self.lost += lost
        return lost

    def _at_crazyflie(self, packet: bytes) -> None:
        if not self.crazyflie.node.powered:  # switched off: nobody answers
            return
        reply = self.crazyflie.handle_app(packet)
        if not self._lose():
            self.arena.loop.at(self.arena.now + self._delay(), self._at_host, reply)

    def _at_host(self, reply: bytes) -> None:
        if self._reply is None and (self._accept is None or self._accept(reply)):
            self._reply = reply

    def send_external_position(self, position: tuple[float, float, float]) -> None:
        if not self._open:
            raise LinkError("sim:// link is not open")
        if not self._lose():  # the radio link's latency and loss, as for app packets
            self.arena.loop.at(self.arena.now + self._delay(), self.crazyflie.receive_external_position,
                               tuple(float(v) for v in position))

    def request(self, packet: bytes, timeout_s: float,
                accept: Callable[[bytes], bool] | None = None) -> bytes | None:
        if not self._open:
            raise LinkError("sim:// link is not open")
        if len(packet) > MAX_PACKET:
            raise LinkError(f"packet of {len(packet)} bytes does not fit the app channel ({MAX_PACKET})")
        self._reply, self._accept = None, accept
        self.sent += 1
        t0 = self.arena.now
        if not self._lose():
            self.arena.loop.at(t0 + self._delay(), self._at_crazyflie, bytes(packet))
        self.arena.run_until(t0 + timeout_s, stop=lambda: self._reply is not None)
        return self._reply


class RealtimeSimTransport(SimTransport):
    """The same link, with the arena advanced to the wall clock before each request."""

    def __init__(self, arena: Arena, model: LinkModel = LinkModel(), seed: int = 0) -> None:
        super().__init__(arena, model, seed)
        self._wall = MonotonicClock()
        self._clock = self._wall
        self._t0 = 0.0

    def open(self) -> None:
        super().open()
        self._t0 = self._wall.now() - self.arena.now

    def arena_time(self, t_wall: float) -> float:
        """The arena's time at wall-clock time t_wall (for pairing poses with truth)."""
        return t_wall - self._t0

    def request(self, packet: bytes, timeout_s: float,
                accept: Callable[[bytes], bool] | None = None) -> bytes | None:
        self.arena.run_until(self._wall.now() - self._t0)
        reply = super().request(packet, timeout_s, accept)
        # the simulated round trip took simulated time: let as much wall time pass
        self._wall.sleep_until(self._t0 + self.arena.now)
        return reply
