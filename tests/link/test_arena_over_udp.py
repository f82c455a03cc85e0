"""`uwbloc sim --serve-udp`'s server: the simulated arena in real time, polled through cflib."""
from __future__ import annotations

import time
from collections.abc import Callable

from uwbloc.link.cflib_link import CflibTransport
from uwbloc.protocol import AppAttitude, AppDistances, AppPoll, DistFlag, PollKind, decode_app
from uwbloc.scenario import load_scenario
from uwbloc.sim.arena import Arena
from uwbloc.sim.crtp_arena import serve_arena

from .cflib_params import start_log

Make = Callable[..., CflibTransport]


def test_arena_ranges_in_real_time_behind_udp(transports: Make) -> None:
    scenario = load_scenario(None)
    arena = Arena(scenario.arena)
    t_start = time.monotonic()
    with serve_arena(arena, port=0) as server:
        t = transports(server.uri)
        t.open()
        time.sleep(0.3)  # rangings go on whether or not anyone polls
        reply = t.request(AppPoll(what=PollKind.DISTANCES).encode(), 0.5)
        assert reply is not None
        d = decode_app(reply)
        assert isinstance(d, AppDistances) and d.anchor_total == len(scenario.anchors.ids)
        assert sum(bool(e.flags & DistFlag.VALID) for e in d.entries) >= 3
        assert 0.25 <= arena.now <= time.monotonic() - t_start  # the arena keeps to the wall clock
        a = decode_app(t.request(AppPoll(what=PollKind.ATTITUDE).encode(), 0.5) or b"")
        assert isinstance(a, AppAttitude) and abs(a.t_ms - arena.now * 1000) < 100
        stream = start_log(t, ["uwbloc.rangings", "uwbloc.rate"], 100)
        try:
            first = stream.get(1.0)
            later = None
            for _ in range(5):
                later = stream.get(1.0)
        finally:
            stream.stop()
        assert first is not None and later is not None
        assert later.values["uwbloc.rangings"] > first.values["uwbloc.rangings"]
        assert later.values["uwbloc.rate"] > 10  # successful rangings per second


def test_an_external_position_through_cflib_reaches_the_simulated_crazyflie(transports: Make) -> None:
    """CflibTransport.send_external_position is cflib's extpos: the server decodes the
    localization port's packet and the arena's Crazyflie receives the position."""
    arena = Arena(load_scenario(None).arena)
    with serve_arena(arena, port=0) as server:
        t = transports(server.uri)
        t.open()
        t.send_external_position((1.25, -0.5, 0.75))
        deadline = time.monotonic() + 2.0
        while arena.crazyflie.external_positions == 0 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert arena.crazyflie.external_positions == 1
        assert arena.crazyflie.last_external_position is not None
        assert arena.crazyflie.last_external_position[1] == (1.25, -0.5, 0.75)  # exact in float32
