"""The LocalisationServer: seed table 4.1 in all four states, the fallbacks when a source goes
silent (and that every pose says so), and the flying area."""
from __future__ import annotations

import pytest

from uwbloc.classroom.areas import Area, AreaError
from uwbloc.classroom.localisation import MOCAP_STALE_S, UWB_STALE_S, LocalisationServer, UwbPose, table_4_1
from uwbloc.classroom.schema import MocapPose, StationPose


class Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


@pytest.fixture
def rig():  # type: ignore[no-untyped-def]
    clock, out = Clock(), []
    server = LocalisationServer("cf1", out.append, clock=clock)
    return server, clock, out


def mocap(x: float = 1.0) -> MocapPose:
    return MocapPose("cf1", 1, 1.0, (x, 2.0, 1.0), (0.0, 0.0, 0.0, 1.0))


def uwb(x: float = 1.1) -> UwbPose:
    return UwbPose(1.0, (x, 2.0, 1.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), "ok", 0.004)


@pytest.mark.parametrize("teacher, student, source", [(True, True, "uwb"), (True, False, "mocap"),
                                                      (False, True, "mocap"), (False, False, "mocap")])
def test_table_4_1(rig, teacher: bool, student: bool, source: str) -> None:  # type: ignore[no-untyped-def]
    assert table_4_1(teacher, student) == source
    server, clock, out = rig
    server.set_permission(teacher)
    server.set_selection(student)
    server.on_uwb(uwb())
    server.on_mocap(mocap())  # both sources flowing: whichever came first was a fallback
    out.clear()
    clock.t += 0.01
    server.on_mocap(mocap())
    server.on_uwb(uwb())
    assert out and {p.source for p in out} == {source}
    assert not any(p.fallback for p in out)
    assert server.state.source == source


def test_mocap_dropout_falls_back_to_uwb_where_allowed_and_says_so(rig) -> None:  # type: ignore[no-untyped-def]
    server, clock, out = rig
    server.set_permission(True)  # allowed, but the student flies on motion capture
    server.on_mocap(mocap())
    server.on_uwb(uwb())
    assert out[-1].source == "mocap"
    clock.t += MOCAP_STALE_S / 2
    server.on_uwb(uwb())
    assert server.state.source == "mocap"  # not yet stale
    clock.t += MOCAP_STALE_S
    server.on_uwb(uwb())
    assert out[-1].source == "uwb" and out[-1].fallback
    assert server.state.fallback and "motion capture lost" in server.state.reason
    server.on_mocap(mocap())  # the cameras see it again
    assert out[-1].source == "mocap" and not out[-1].fallback


def test_mocap_dropout_without_permission_leaves_no_source(rig) -> None:  # type: ignore[no-untyped-def]
    server, clock, out = rig
    server.set_permission(False)
    server.on_mocap(mocap())
    n = len(out)
    clock.t += MOCAP_STALE_S * 2
    server.on_uwb(uwb())
    assert len(out) == n  # nothing forwarded: the UWB estimate is not permitted
    assert server.tick().source == "none"
    assert "UWB not allowed" in server.state.reason


def test_uwb_loss_falls_back_to_mocap(rig) -> None:  # type: ignore[no-untyped-def]
    server, clock, out = rig
    server.set_permission(True)
    server.set_selection(True)
    server.on_uwb(uwb())
    assert out[-1].source == "uwb"
    clock.t += UWB_STALE_S * 2
    server.on_mocap(mocap())
    assert out[-1].source == "mocap" and out[-1].fallback


def test_switches_are_reported_once(rig) -> None:  # type: ignore[no-untyped-def]
    clock, out, switches = Clock(), [], []
    server = LocalisationServer("cf1", out.append, clock=clock, on_switch=switches.append)
    for _ in range(5):
        server.on_mocap(mocap())
    assert [s.source for s in switches] == ["mocap"]


def test_flying_area(rig) -> None:  # type: ignore[no-untyped-def]
    server, clock, out = rig
    server.on_mocap(mocap(1.0))
    assert out[-1].area == "none"
    server.set_area(Area((0.0, 0.0, 0.0), (2.0, 3.0, 2.0)))
    server.on_mocap(mocap(1.0))
    assert out[-1].area == "inside"
    server.on_mocap(mocap(2.5))
    assert out[-1].area == "outside"
    assert server.outside_poses == 1


def test_sequence_counts_every_pose(rig) -> None:  # type: ignore[no-untyped-def]
    server, clock, out = rig
    for _ in range(4):
        server.on_mocap(mocap())
    assert [p.seq for p in out] == [0, 1, 2, 3]
    assert all(isinstance(p, StationPose) and p.attitude_deg == (0.0, 0.0, 0.0) for p in out)


@pytest.mark.parametrize("lo, hi", [((0, 0, 0), (1, 1, 0.05)), ((0, 0, 0), (float("inf"), 1, 1)),
                                    ((1, 1, 1), (0, 0, 0))])
def test_bad_areas(lo, hi) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(AreaError):
        Area(lo, hi)
