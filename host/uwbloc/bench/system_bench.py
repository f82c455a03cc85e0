"""Speed of the whole system, each figure against a baseline measured in the same run.

pipeline: the host's own work per poll (decode the replies, localize, judge anchors, fuse the
  attitude, build the pose), timed on a tape of reply bytes recorded from a simulated flight,
  so the link and the Crazyflie cost nothing. Reported as the share of one core at the 15 ms
  poll (target < 1 %) and against the seed's method on the same tape.
decode: the hot path's packet decode against the bare compiled construct parse it is built on.
link: app-channel round trips per second through real cflib over UDP to the simulated
  Crazyflie, against the 133/s that 66 poses/s with two polls each need.
simulation: simulated seconds per wall second of the default scenario with the C core in
  every node and the host in the loop (target >= 20x), against the arena alone (ranging with
  no host polling), so the host's share of the simulation is visible.
"""
from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from typing import Literal
from dataclasses import dataclass

from uwbloc.link.clock import SteppedClock
from uwbloc.link.transport import Clock, Transport
from uwbloc.pipeline.runner import HostPipeline
from uwbloc.scenario import Scenario, load_scenario
from uwbloc.sim.arena import Arena
from uwbloc.sim.link import SimTransport


class _Recording(Transport):
    """Passes requests to a real transport and keeps each (request, reply, time)."""

    def __init__(self, inner: Transport) -> None:
        self.inner = inner
        self.uri = inner.uri
        self.tape: list[tuple[bytes, bytes | None, float]] = []

    @property
    def clock(self) -> Clock:
        return self.inner.clock

    def open(self) -> None:
        self.inner.open()

    def close(self) -> None:
        self.inner.close()

    def request(self, packet: bytes, timeout_s: float, accept: Callable[[bytes], bool] | None = None) -> bytes | None:
        reply = self.inner.request(packet, timeout_s, accept)
        self.tape.append((packet, reply, self.inner.clock.now()))
        return reply


class TapeTransport(Transport):
    """Plays a recorded tape back: every request gets its recorded reply at once."""
    uri = "tape://"

    def __init__(self, tape: list[tuple[bytes, bytes | None, float]]) -> None:
        self.tape = tape
        self._i = 0
        self._clock = SteppedClock()

    @property
    def clock(self) -> Clock:
        return self._clock

    @property
    def exhausted(self) -> bool:
        """Every recorded reply has been played."""
        return self._i >= len(self.tape)

    def open(self) -> None:
        self._i = 0

    def close(self) -> None:
        pass

    def request(self, packet: bytes, timeout_s: float, accept: Callable[[bytes], bool] | None = None) -> bytes | None:
        if self.exhausted:
            return None
        _, reply, t = self.tape[self._i]
        self._i += 1
        self._clock.t = t
        return reply


@dataclass(frozen=True)
class PipelineBench:
    method: str
    polls: int
    us_per_poll: float
    core_share_at_15ms: float
    fixes_per_s: float

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


def record_tape(sc: Scenario, seconds: float) -> list[tuple[bytes, bytes | None, float]]:
    arena = Arena(sc.arena)
    rec = _Recording(SimTransport(arena, sc.link, seed=sc.arena.seed + 1))
    pipeline = HostPipeline(rec, sc.anchors, sc.host)
    for _ in pipeline.run(seconds):
        pass
    return rec.tape


def bench_pipeline(sc: Scenario, tape: list[tuple[bytes, bytes | None, float]],
                   method: Literal["ekf", "solver", "seed"]) -> PipelineBench:
    host = dataclasses.replace(sc.host, localizer=dataclasses.replace(sc.host.localizer, method=method))
    transport = TapeTransport(tape)
    pipeline = HostPipeline(transport, sc.anchors, host)
    pipeline.start()
    polls = 0
    t0 = time.process_time()
    while not transport.exhausted:
        pipeline.step()
        polls += 1
    cpu = time.process_time() - t0
    per = cpu / max(polls, 1)
    return PipelineBench(method, polls, per * 1e6, per / sc.host.poll.period_s, pipeline.stats.poses / cpu)


def sim_speed(sc: Scenario, seconds: float, with_host: bool) -> float:
    arena = Arena(sc.arena)
    t0 = time.perf_counter()
    if with_host:
        pipeline = HostPipeline(SimTransport(arena, sc.link, seed=sc.arena.seed + 1), sc.anchors, sc.host)
        for _ in pipeline.run(seconds):
            pass
    else:
        arena.run_until(seconds)
    return seconds / (time.perf_counter() - t0)


def run(print_fn: Callable[[str], None] = print, seconds: float = 10.0) -> dict:
    sc = load_scenario(None)
    tape = record_tape(sc, seconds)
    rows = [bench_pipeline(sc, tape, m) for m in ("ekf", "seed")]
    ekf, seed = rows
    print_fn(f"pipeline (ekf): {ekf.us_per_poll:.0f} us of CPU per poll = {ekf.core_share_at_15ms:.2%} of one core at "
             f"15 ms ({ekf.fixes_per_s:.0f} fixes/s); seed method on the same tape {seed.us_per_poll:.0f} us "
             f"(ekf / seed {ekf.us_per_poll / seed.us_per_poll:.2f})")
    dec = bench_decode()
    print_fn(f"decode: AppDistances.decode {dec['decode_us']:.1f} us, the compiled construct parse alone "
             f"{dec['compiled_construct_us']:.1f} us (decode / parse {dec['decode_over_parse']:.2f})")
    from uwbloc.sim.crtp_bench import REQUIRED_ROUND_TRIPS_PER_S, bench_udp_link

    udp = bench_udp_link(min(2.0, seconds))
    print_fn(f"link: {udp.summary()} ({udp.per_s / REQUIRED_ROUND_TRIPS_PER_S:.0f}x the need)")
    full = sim_speed(sc, seconds, with_host=True)
    bare = sim_speed(sc, seconds, with_host=False)
    print_fn(f"simulation: {full:.1f}x real time with the host in the loop, {bare:.1f}x for the arena alone "
             f"(host share of the simulation {1 - full / bare:.0%})")
    return {"pipeline": [r.to_dict() for r in rows], "decode": dec,
            "udp_link": {"round_trips_per_s": udp.per_s, "needed_per_s": REQUIRED_ROUND_TRIPS_PER_S,
                         "p99_ms": udp.p99_ms, "timeouts": udp.timeouts},
            "sim_speed_x": full, "sim_speed_arena_only_x": bare}


def bench_decode(repeats: int = 5, number: int = 2000) -> dict[str, float]:
    """AppDistances.decode (the frame checks, construct's compiled parser, the spec's value checks
    and the dataclass) against the bare compiled construct parse of the same bytes, in the same
    run: what the checks and the typed result cost on top of the fastest construct parser."""
    import timeit

    from uwbloc.protocol import AppDistances, DistanceEntry, DistFlag, generated

    data = AppDistances(seq=7, page=0, anchor_total=6, newest_age_ms=3,
                        entries=tuple(DistanceEntry(4000 + i, DistFlag.VALID | DistFlag.FRESH, i)
                                      for i in range(6))).encode()
    compiled = generated._CS_APP_DISTANCES  # Struct(...).compile(), what decode() parses with
    ours = min(timeit.repeat(lambda: AppDistances.decode(data), number=number, repeat=repeats)) / number
    base = min(timeit.repeat(lambda: compiled.parse(data), number=number, repeat=repeats)) / number
    return {"decode_us": ours * 1e6, "compiled_construct_us": base * 1e6, "decode_over_parse": ours / base}
