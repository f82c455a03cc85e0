"""Serve the simulated arena's Crazyflie over UDP in real time (`uwbloc sim --serve-udp PORT`).

The arena is a discrete-event simulation; here it is advanced to the wall clock by the server's
tick (before every packet and log sample, and at least every 50 ms), so rangings happen at
their real rate whether or not anyone polls. App-channel requests are answered by the arena's
own `SimCrazyflie.handle_app`, exactly as the in-process `sim://` link answers them.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING

from .crtp_plugin import CrtpPlugin, tag_engine_plugin
from .crtp_server import DEFAULT_PORT, CrtpUdpServer

if TYPE_CHECKING:
    from .arena import Arena


class RealtimeArena:
    """Maps wall-clock time onto arena time (arena t = wall t - offset) and keeps up."""

    def __init__(self, arena: Arena, clock: Callable[[], float] = time.monotonic) -> None:
        self.arena = arena
        self.clock = clock
        self.offset = clock() - arena.now
        self._attitude: tuple[float, tuple[int, int, float, float, float]] | None = None

    def arena_time(self, wall_s: float) -> float:
        return wall_s - self.offset

    def advance(self, wall_s: float) -> None:
        t = self.arena_time(wall_s)
        if t > self.arena.now:
            self.arena.run_until(t)

    def handle(self, request: bytes, wall_s: float) -> bytes:
        self.advance(wall_s)
        return self.arena.crazyflie.handle_app(request)

    def attitude(self, _arena_s: float) -> tuple[int, int, float, float, float]:
        # Log variables read the onboard estimate at most once per simulated millisecond, so
        # logging does not consume the estimate's noise and sequence numbers much faster than
        # the deck's own estimator would produce them.
        t = self.arena.now
        if self._attitude is None or t - self._attitude[0] >= 1e-3:
            self._attitude = (t, self.arena.crazyflie.attitude.sample(t))
        return self._attitude[1]


def arena_plugin(rt: RealtimeArena) -> CrtpPlugin:
    """The arena's Crazyflie as a CRTP plug-in: its app channel, its tag engine's statistics
    and eq. 5.2 settings, and its onboard attitude as stabilizer.roll/pitch/yaw."""
    engine_side = tag_engine_plugin(rt.arena.crazyflie.engine, clock=lambda: rt.arena.now,
                                    attitude=rt.attitude)
    return CrtpPlugin(rt.handle, engine_side.log_vars, engine_side.params)


def serve_arena(arena: Arena, port: int = DEFAULT_PORT, *, host: str = "127.0.0.1") -> CrtpUdpServer:
    """A server (not started: call start() or serve_forever()) for the arena's Crazyflie."""
    rt = RealtimeArena(arena)
    plugin = arena_plugin(rt)
    return CrtpUdpServer(plugin.handler, plugin.log_vars, plugin.params, port=port, host=host,
                         clock=rt.clock, tick=rt.advance,
                         on_external_position=arena.crazyflie.receive_external_position)
