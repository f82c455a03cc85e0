"""A simulated classroom of three station processes on loopback, and the faults of a course,
each measured: every pose reaching the teacher; an anchor change reaching every station within
1 s; a motion-capture dropout falling back to UWB where allowed (and saying so); a vanished
station shown as gone within 1 s; a teacher restart that the stations fly through and recover
from by themselves. The tests share one classroom and run in this order."""
from __future__ import annotations

import time
from pathlib import Path

import pytest

from uwbloc.classroom_sim import faults
from uwbloc.classroom_sim.session import SimClassroom

pytestmark = [pytest.mark.timeout(240), pytest.mark.slow]
ANCHOR_OFF_S = 22.0


@pytest.fixture(scope="module")
def room(tmp_path_factory):  # type: ignore[no-untyped-def]
    # anchor 4 is switched off in every copy of the room for a while (arena time from the start).
    # The ideal room: these tests time the course's own machinery (table 4.1, the bus, presence),
    # which needs every UWB station's poses `ok`; in the realistic room a station's UWB poses are
    # `degraded` part of the time and it falls back to motion capture, as table 4.1 says it should.
    r = SimClassroom(3, Path(tmp_path_factory.mktemp("classroom")), anchors_off=((4, ANCHOR_OFF_S, ANCHOR_OFF_S + 4),),
                     room="ideal")
    try:
        r.start_teacher()
        r.setup_room()
        r.spawn_students()
        assert r.wait_flowing(90) is not None, _logs(r)
        yield r
    finally:
        r.close()


def _logs(r: SimClassroom) -> str:
    return "\n".join(f"--- {s.name}\n{s.log_file.read_text()[-2000:]}" for s in r.stations.values()
                     if s.log_file.exists())


def test_every_pose_reaches_the_teacher(room: SimClassroom) -> None:
    m = room.measure(4.0)
    assert m["poses_lost"] == 0, m
    for cf, s in m["students"].items():
        assert s["received"] > 0.8 * 4.0 * 60, (cf, s)   # UWB at ~66/s, motion capture at 100/s
        assert s["lost"] == 0 and s["out_of_order"] == 0, (cf, s)
    assert m["latency_ms"]["p50"] < 20, m["latency_ms"]
    sources = {cf: s["source"] for cf, s in room.snapshot()["students"].items()}
    assert sources == {"cf1": "uwb", "cf2": "mocap", "cf3": "uwb"}  # every other student selects UWB
    assert room.snapshot()["students"]["cf3"]["status"] in ("ok", "outside its area")


def test_a_controller_takes_its_stations_poses_from_the_bus(room: SimClassroom) -> None:
    from uwbloc.classroom import PoseClient

    assert room.teacher is not None
    seen = []
    with PoseClient("cf1", teacher=room.endpoint, key_file=room.teacher.secrets.key_file("cf1")) as client:
        client.on_pose(seen.append)
        poses = []
        for pose in client.poses(timeout_s=2.0):
            poses.append(pose)
            if len(poses) == 30:
                break
    assert len(poses) == 30 and len(seen) >= 30
    assert {p.cf for p in poses} == {"cf1"} and {p.source for p in poses} == {"uwb"}  # each says its source
    seqs = [p.seq for p in poses]
    assert seqs == list(range(seqs[0], seqs[0] + 30))  # in order, none missing
    assert all(p.area in ("inside", "outside") for p in poses)


def test_an_anchor_change_reaches_every_station_within_1s(room: SimClassroom) -> None:
    r = faults.anchor_change(room)
    assert r["max_s"] is not None and r["max_s"] <= 1.0, r
    # the UWB stations fly on, on the new anchors
    cf1 = lambda s: s["students"]["cf1"]  # noqa: E731
    assert room.wait_for(lambda s: cf1(s)["source"] == "uwb" and cf1(s)["pose_rate_hz"] > 30, 5.0) is not None


def test_a_mocap_dropout_falls_back_to_uwb_where_allowed_and_says_so(room: SimClassroom) -> None:
    assert room.teacher is not None
    r = faults.mocap_dropout(room, "cf2", 1.5)
    assert r["switched_after_s"] is not None and r["switched_after_s"] <= 1.0, r
    assert r["fallback_flag"] and "motion capture lost" in r["message"], r
    assert r["back_on_mocap_after_s"] is not None, r
    room.teacher.set_uwb_allowed(False)  # where UWB is not allowed there is no fallback, and it says so
    try:
        r = faults.mocap_dropout(room, "cf2", 1.0)
        assert r["switched_after_s"] is not None and "UWB not allowed" in r["message"], r
        assert r["back_on_mocap_after_s"] is not None, r
    finally:
        room.teacher.set_uwb_allowed(True)


def test_each_anchors_health_as_the_stations_report_it(room: SimClassroom) -> None:
    def health(s: dict) -> str:  # type: ignore[type-arg]
        return s["anchor_health"].get("4", {}).get("state", "ok")
    left = ANCHOR_OFF_S + 10 - (time.monotonic() - room.world.epoch)
    assert room.wait_for(lambda s: health(s) == "dead", max(1.0, left)) is not None
    # every station's own pipeline sees it (within its monitor's dead time)
    everyone = room.wait_for(lambda s: set(s["anchor_health"]["4"]["reports"]) == {"cf1", "cf2", "cf3"}, 3.0)
    s = room.snapshot()
    assert everyone is not None, s["anchor_health"]
    assert s["anchor_health"].get("1", {}).get("state", "ok") == "ok"
    assert room.wait_for(lambda s: health(s) == "ok", 15.0) is not None  # switched on again: recovered


def test_a_vanished_station_is_shown_as_gone_within_1s(room: SimClassroom) -> None:
    killed = faults.vanish(room, "cf3", "kill")      # the process dies: its connection closes
    assert killed["gone_after_s"] is not None and killed["gone_after_s"] <= 1.0, killed
    assert room.snapshot()["students"]["cf3"]["status"] == "gone"
    frozen = faults.vanish(room, "cf1", "freeze")    # a hung computer or a pulled cable: the lease expires
    assert frozen["gone_after_s"] is not None and frozen["gone_after_s"] <= 1.0, frozen
    assert frozen["back_after_s"] is not None, frozen  # and it comes back by itself


def test_a_teacher_restart_is_flown_through(room: SimClassroom) -> None:
    r = faults.teacher_restart(room, away_s=2.0)
    assert r["revision_kept"], r                     # the same anchors and flags
    assert r["all_back_after_s"] is not None and r["all_back_after_s"] < 5.0, (r, _logs(room))
    for cf in ("cf1", "cf2"):  # poses went on during the two seconds away (about 66 a second on UWB)
        assert r["poses_while_away_and_back"][cf] > 100, r
    reports = room.stop_students()
    assert reports["cf2"]["fallback_poses"] > 50, reports["cf2"]  # on UWB while motion capture was away
    assert any("motion capture lost" in m for m in reports["cf2"]["messages"])
    assert reports["cf1"]["by_source"]["uwb"] > 0 and reports["cf1"]["refused"] == {}
