"""TWR time slots from the classroom registry (several Crazyflies in one room): the
teacher's registry puts each Crazyflie in a slot, the station hands it to its deck, and the deck
reports ranging there; a slot changed on the dashboard moves the running deck, over the same
link. Everything on loopback, every wait bounded."""
from __future__ import annotations

from pathlib import Path

import pytest

from uwbloc.classroom.bus import BusConfig
from uwbloc.classroom.student import StudentConfig, StudentRunner
from uwbloc.classroom.teacher import TeacherError
from uwbloc.classroom_sim.world import sim_transport
from uwbloc.scenario import load_scenario

from .conftest import make_teacher, wait_until

pytestmark = pytest.mark.timeout(120)


def test_the_registry_slot_reaches_the_deck_and_moves_it(tmp_path: Path) -> None:
    teacher = make_teacher(tmp_path, slot_count=4).start()
    student = None
    try:
        teacher.manager.load_anchors(load_scenario(None).anchors)
        # cf1 is E7E7E7E701, cf2 E7E7E7E702: slots 1 and 2 of 4 by radio address
        assert [teacher.registry.slot_of(teacher.registry.get(n)) for n in ("cf1", "cf2")] == [1, 2]
        bus = BusConfig(mode="client", connect=teacher.config.listen, user="cf1",
                        password=teacher.secrets.station_keys["cf1"], open_wait_s=10.0)
        student = StudentRunner(StudentConfig("cf1", bus), lambda uri: sim_transport(None, None),
                                load_scenario(None).host).start()
        assert wait_until(lambda: student.status().slots == 4 and student.status().slot == 1, 30.0) is not None, \
            student.status()
        with pytest.raises(TeacherError, match="same time slot 2"):
            teacher.set_slot("cf1", 2)          # cf2's
        teacher.set_slot("cf1", 3)
        assert wait_until(lambda: student.status().slot == 3, 20.0) is not None, student.status()
        link = student.pipeline
        assert link is not None
        poses = link.poses
        assert wait_until(lambda: link.poses > poses + 30, 20.0) is not None   # ranging on, in its new slot
        assert student.pipeline is link and student.status().link == "ok"     # on the same open link
        assert wait_until(lambda: teacher.snapshot()["students"]["cf1"].get("deck_slot") == "3/4", 10.0) \
            is not None, teacher.snapshot()["students"]["cf1"]
        assert teacher.snapshot()["students"]["cf1"]["slot"] == 3
    finally:
        if student is not None:
            student.close()
        teacher.stop()


def test_extpos_hands_the_ok_poses_to_the_onboard_estimator(tmp_path: Path) -> None:
    """student --extpos: every pose safe to fly on also goes to the Crazyflie as external
    position (cflib extpos); the simulated Crazyflie receives it after the link's latency."""
    teacher = make_teacher(tmp_path).start()
    student = None
    made = []

    def transport(uri: str):  # type: ignore[no-untyped-def]
        made.append(sim_transport(None, None))
        return made[-1]
    try:
        teacher.manager.load_anchors(load_scenario(None).anchors)
        teacher.set_uwb_allowed(True)
        bus = BusConfig(mode="client", connect=teacher.config.listen, user="cf1",
                        password=teacher.secrets.station_keys["cf1"], open_wait_s=10.0)
        student = StudentRunner(StudentConfig("cf1", bus, use_uwb=True, extpos=True), transport,
                                load_scenario(None).host).start()
        assert wait_until(lambda: bool(made) and made[0].crazyflie.external_positions > 50, 40.0) is not None, \
            student.status()
        cf = made[0].crazyflie
        t, p = cf.last_external_position
        truth = cf.truth(t)[0]
        assert max(abs(a - b) for a, b in zip(p, truth)) < 0.5, (p, truth)
        assert student.status().extpos_sent >= cf.external_positions
    finally:
        if student is not None:
            student.close()
        teacher.stop()
