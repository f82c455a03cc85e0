"""How many app-channel round trips per second a link sustains, and with what latency.

`measure_round_trips` times requests through any Transport; `bench_udp_link` runs the whole
software-in-the-loop path (CflibTransport -> cflib's udp driver -> CrtpUdpServer -> the deck's
tag engine) on loopback. The system needs a distances poll and an attitude poll per pose every
15 ms, i.e. at least 133 round trips per second, each well inside 7.5 ms.
"""
from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from uwbloc.link.transport import Transport

#: Two polls per pose every 15 ms.
REQUIRED_ROUND_TRIPS_PER_S = 2 / 0.015


@dataclass(frozen=True)
class RoundTripReport:
    uri: str
    round_trips: int
    timeouts: int
    duration_s: float
    p50_ms: float
    p99_ms: float
    max_ms: float
    connect_time_s: float | None = None

    @property
    def per_s(self) -> float:
        return self.round_trips / self.duration_s if self.duration_s > 0 else 0.0

    def summary(self) -> str:
        connect = f", connect {self.connect_time_s * 1e3:.0f} ms" if self.connect_time_s is not None else ""
        return (f"{self.uri}: {self.per_s:.0f} round trips/s ({self.round_trips} in {self.duration_s:.2f} s, "
                f"{self.timeouts} timeouts), latency p50 {self.p50_ms:.2f} ms p99 {self.p99_ms:.2f} ms "
                f"max {self.max_ms:.2f} ms{connect}; needed {REQUIRED_ROUND_TRIPS_PER_S:.0f}/s")


def measure_round_trips(transport: Transport, requests: Sequence[bytes], *, duration_s: float = 1.0,
                        timeout_s: float = 0.1, accept: Callable[[bytes, bytes], bool] | None = None,
                        max_round_trips: int = 1_000_000) -> RoundTripReport:
    """Send requests (cycling through them) back to back for duration_s on an open transport.
    accept(request, reply) says whether a reply answers its request (default: any reply)."""
    if not requests:
        raise ValueError("measure_round_trips needs at least one request")
    latencies: list[float] = []
    timeouts = 0
    t_start = time.perf_counter()
    end = t_start + duration_s
    i = 0
    while time.perf_counter() < end and i < max_round_trips:
        req = requests[i % len(requests)]
        i += 1
        t0 = time.perf_counter()
        check = (lambda r, q=req: accept(q, r)) if accept is not None else None
        reply = transport.request(req, timeout_s, check)
        if reply is None:
            timeouts += 1
        else:
            latencies.append(time.perf_counter() - t0)
    elapsed = time.perf_counter() - t_start
    ms = sorted(x * 1e3 for x in latencies) or [float("nan")]
    p99 = ms[min(len(ms) - 1, int(0.99 * len(ms)))]
    return RoundTripReport(transport.uri, len(latencies), timeouts, elapsed, statistics.median(ms), p99, ms[-1],
                           getattr(transport, "connect_time_s", None))


def bench_udp_link(duration_s: float = 1.0, *, cache_dir: str | Path | None = None,
                   anchors: int = 6) -> RoundTripReport:
    """Serve a tag engine on an ephemeral loopback port and poll it through real cflib, a
    distances poll and an attitude poll in turn, as the pose loop does."""
    from uwbloc.core.engines import NullRadio, TagEngine, TagSettings
    from uwbloc.link.cflib_link import CflibTransport
    from uwbloc.protocol import ADDR_TAG_BASE, PAN_ID, AppPoll, AppType, PollKind

    from .crtp_plugin import tag_engine_plugin
    from .crtp_server import CrtpUdpServer

    engine = TagEngine(NullRadio(), TagSettings(pan_id=PAN_ID, address=ADDR_TAG_BASE,
                                                  anchor_ids=tuple(range(1, anchors + 1))))
    plugin = tag_engine_plugin(engine, attitude=lambda now: (1, int(now * 1000) & 0xFFFFFFFF, 0.5, -1.0, 90.0))
    requests = [AppPoll(what=PollKind.DISTANCES).encode(), AppPoll(what=PollKind.ATTITUDE).encode()]

    def answers(req: bytes, reply: bytes) -> bool:
        want = AppType.DISTANCES if req[AppPoll.OFFSETS["what"]] == PollKind.DISTANCES else AppType.ATTITUDE
        return bool(reply) and reply[0] == want

    with CrtpUdpServer(plugin.handler, plugin.log_vars, plugin.params, port=0) as server:
        with CflibTransport(server.uri, cache_dir=cache_dir) as t:
            return measure_round_trips(t, requests, duration_s=duration_s, accept=answers)
