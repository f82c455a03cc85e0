"""The deck's tag engine served over udp:// and used through real cflib, as the daemon uses a
simulated Crazyflie: app-channel polls, its log variables, its eq. 5.2 parameters, throughput."""
from __future__ import annotations

import time
from collections.abc import Callable, Iterator

import pytest

from uwbloc.core.engines import TagEngine, TagSettings
from uwbloc.link.cflib_link import CflibTransport
from uwbloc.protocol import (ADDR_TAG_BASE, PAN_ID, AppAttitude, AppConfig, AppDistances, AppPoll, AppStats,
                             PollKind, decode_app)
from uwbloc.core.engines import NullRadio
from uwbloc.sim.crtp_bench import REQUIRED_ROUND_TRIPS_PER_S, bench_udp_link
from uwbloc.sim.crtp_plugin import tag_engine_plugin
from uwbloc.sim.crtp_server import CrtpUdpServer

from .cflib_params import get_param, log_names, set_param, start_log

Make = Callable[..., CflibTransport]
ATTITUDE = (5, 1234, 1.5, -2.25, 90.0)


@pytest.fixture
def engine() -> TagEngine:
    return TagEngine(NullRadio(), TagSettings(pan_id=PAN_ID, address=ADDR_TAG_BASE, anchor_ids=(1, 2, 3),
                                                threshold_mm=300, rho_permille=500))


@pytest.fixture
def tag_server(engine: TagEngine) -> Iterator[CrtpUdpServer]:
    plugin = tag_engine_plugin(engine, attitude=lambda now: ATTITUDE)
    with CrtpUdpServer(plugin.handler, plugin.log_vars, plugin.params, port=0) as s:
        yield s


def feed(engine: TagEngine, index: int, mm: int) -> None:
    from uwbloc._core import ffi, lib
    table = ffi.addressof(engine.ctx, "table")
    assert lib.dist_table_update(table, index, mm, round(time.monotonic() * 1e6)) == 0


def poll(t: CflibTransport, what: PollKind, page: int = 0) -> object:
    reply = t.request(AppPoll(what=what, page=page).encode(), 0.5)
    assert reply is not None
    return decode_app(reply)


def test_polls_round_trip(engine: TagEngine, tag_server: CrtpUdpServer, transports: Make) -> None:
    feed(engine, 0, 1500)
    feed(engine, 2, 4200)
    t = transports(tag_server.uri)
    t.open()
    d = poll(t, PollKind.DISTANCES)
    assert isinstance(d, AppDistances) and d.anchor_total == 3
    assert [e.distance_mm for e in d.entries[:3]] == [1500, 0, 4200]
    a = poll(t, PollKind.ATTITUDE)
    assert isinstance(a, AppAttitude) and (a.seq, a.t_ms, a.roll_deg, a.pitch_deg, a.yaw_deg) == ATTITUDE
    s = poll(t, PollKind.STATS)
    assert isinstance(s, AppStats) and s.entries[0].rangings == 1


def test_eq52_parameters_change_the_engine(engine: TagEngine, tag_server: CrtpUdpServer, transports: Make) -> None:
    t = transports(tag_server.uri)
    t.open()
    assert (get_param(t, "uwbloc.threshold"), get_param(t, "uwbloc.rho")) == ("300", "500")
    feed(engine, 1, 2000)
    assert set_param(t, "uwbloc.threshold", 150) == "150"
    assert set_param(t, "uwbloc.rho", 250) == "250"
    cfg = poll(t, PollKind.CONFIG)  # what the deck reports over the app channel
    assert isinstance(cfg, AppConfig) and (cfg.threshold_mm, cfg.rho_permille) == (150, 250)
    assert (engine.ctx.table.cfg.threshold_mm, engine.ctx.table.cfg.rho_permille) == (150, 250)
    assert engine.entries()[1].value_mm == 2000  # changed in place: the table is not re-initialised
    assert set_param(t, "uwbloc.rho", 1500) == "250"  # rho is at most 1000: refused, unchanged


def test_ranging_statistics_as_log_variables(engine: TagEngine, tag_server: CrtpUdpServer, transports: Make) -> None:
    for mm in (1000, 1010, 0, 1020):  # 0 = a failed ranging
        feed(engine, 0, mm)
    t = transports(tag_server.uri)
    t.open()
    assert {"uwbloc.rangings", "uwbloc.failures", "uwbloc.rate", "stabilizer.roll"} <= set(log_names(t))
    stream = start_log(t, ["uwbloc.rangings", "uwbloc.failures", "uwbloc.seq", "stabilizer.roll",
                          "stabilizer.yaw"], 20)
    try:
        sample = stream.get(1.0)
    finally:
        stream.stop()
    assert sample is not None
    v = sample.values
    assert (v["uwbloc.rangings"], v["uwbloc.failures"]) == (4, 1)
    assert (v["stabilizer.roll"], v["stabilizer.yaw"]) == (1.5, 90.0)


def test_throughput_through_cflib_meets_the_pose_rate() -> None:
    report = bench_udp_link(0.5)
    print(report.summary())
    assert report.timeouts == 0
    # Generous: loopback manages thousands per second; the system needs 133.
    assert report.per_s >= 2 * REQUIRED_ROUND_TRIPS_PER_S, report.summary()
    assert report.p99_ms < 7.5, report.summary()
