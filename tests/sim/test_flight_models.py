"""Ground-truth trajectories and the onboard attitude quirks (seed 5.2.2)."""
from __future__ import annotations

import math
import random

import numpy as np
import pytest

from uwbloc.sim.attitude import AttitudeModel, OnboardAttitude, true_attitude
from uwbloc.sim.trajectory import Trajectory, TrajectoryConfig


@pytest.mark.parametrize("kind", ["circle", "figure8"])
@pytest.mark.parametrize("speed", [0.5, 1.0, 1.5])
def test_closed_paths_fly_at_constant_speed(kind: str, speed: float) -> None:
    tr = Trajectory(TrajectoryConfig(kind=kind, speed_mps=speed))
    speeds = [np.linalg.norm(tr.velocity(t)) for t in np.linspace(0.1, 20, 200)]
    assert np.allclose(speeds, speed, rtol=0.02)
    assert all(abs(tr.position(t)[2] - 1.0) < 1e-9 for t in (0, 3.3, 17.0))


def test_figure8_crosses_its_centre_and_spans_its_radius() -> None:
    tr = Trajectory(TrajectoryConfig(kind="figure8", center=(3, 3, 1), radius_m=1.5))
    pts = np.array([tr.position(t) for t in np.linspace(0, tr.length_m, 2000)])
    assert pts[:, 0].min() == pytest.approx(1.5, abs=0.01) and pts[:, 0].max() == pytest.approx(4.5, abs=0.01)
    assert pts[:, 1].max() - pts[:, 1].min() == pytest.approx(1.5, abs=0.02)
    assert np.min(np.linalg.norm(pts[:, :2] - [3, 3], axis=1)) < 0.01


def test_waypoints_pass_through_the_points_and_then_hover() -> None:
    pts = ((1.0, 1.0, 1.0), (3.0, 1.0, 1.5), (3.0, 4.0, 1.0))
    tr = Trajectory(TrajectoryConfig(kind="waypoints", points=pts, speed_mps=1.0))
    path = np.array([tr.position(t) for t in np.linspace(0, tr.length_m, 3000)])
    for p in pts:
        assert np.min(np.linalg.norm(path - p, axis=1)) < 0.01
    assert np.allclose(tr.position(tr.length_m + 5), pts[-1])


def test_hover_holds_still() -> None:
    tr = Trajectory(TrajectoryConfig(kind="hover", center=(1, 2, 1.2)))
    assert np.allclose(tr.position(12.3), (1, 2, 1.2)) and np.allclose(tr.velocity(5), 0)


def test_true_attitude_tilts_into_the_acceleration() -> None:
    tr = Trajectory(TrajectoryConfig(kind="circle", radius_m=1.0, speed_mps=1.5))
    roll, pitch, yaw = true_attitude(tr, 0.0)  # at angle 0 the centripetal pull is along -x
    a = tr.acceleration(0.0)
    assert math.hypot(a[0], a[1]) == pytest.approx(1.5**2 / 1.0, rel=0.02)
    assert pitch == pytest.approx(-math.degrees(math.atan2(2.25, 9.81)), abs=0.3) and abs(roll) < 0.5


def test_onboard_pitch_is_inverted_and_yaw_offset() -> None:
    tr = Trajectory(TrajectoryConfig(kind="circle", radius_m=1.0, speed_mps=1.0, yaw_deg=10.0))
    ob = OnboardAttitude(tr, AttitudeModel(noise_deg=0.0, yaw_misalignment_deg=3.0), random.Random(1))
    _, _, roll, pitch, yaw = ob.sample(2.0)
    r, p, y = true_attitude(tr, 2.0)
    assert roll == pytest.approx(r) and pitch == pytest.approx(-p) and yaw == pytest.approx(y - 3.0)


def test_yaw_drifts_only_in_fast_turns() -> None:
    slow = Trajectory(TrajectoryConfig(kind="circle", radius_m=2.0, speed_mps=0.5, yaw="follow"))  # 14 deg/s
    fast = Trajectory(TrajectoryConfig(kind="circle", radius_m=0.5, speed_mps=1.5, yaw="follow"))  # 172 deg/s
    model = AttitudeModel(noise_deg=0.0, yaw_misalignment_deg=0.0)
    for tr, drifts in ((slow, False), (fast, True)):
        ob = OnboardAttitude(tr, model, random.Random(1))
        _, _, _, _, yaw = ob.sample(10.0)
        err = (yaw - true_attitude(tr, 10.0)[2] + 180) % 360 - 180
        assert (abs(err) > 5.0) == drifts
