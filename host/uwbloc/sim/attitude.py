"""Attitude of the simulated Crazyflie: the truth a motion-capture system would see, and the
onboard estimate with the quirks the seed found (sec. 5.2.2, fig. 5.8-5.10).

Truth: a quadrotor tilts its thrust along a + g, so roll and pitch follow from the path's
acceleration and the yaw (ZYX Euler angles, degrees; positive pitch accelerates +x of the body).
Onboard estimate:
- roll accurate (Gaussian noise `noise_deg`);
- pitch with the inverted sign the stock firmware reports;
- yaw relative to the heading at power-on: off by `yaw_misalignment_deg` (the Crazyflie was not
  placed exactly along +x), and drifting while the yaw rate exceeds `drift_threshold_dps`:
  the drift rate is `drift_gain` times the excess rate.
"""
from __future__ import annotations

import math
import random
from dataclasses import dataclass

from .trajectory import Trajectory

G = 9.81


@dataclass(frozen=True)
class AttitudeModel:
    noise_deg: float = 0.3
    yaw_misalignment_deg: float = 3.0
    drift_threshold_dps: float = 60.0
    drift_gain: float = 0.02


def true_attitude(traj: Trajectory, t: float) -> tuple[float, float, float]:
    a = traj.acceleration(t)
    yaw = traj.yaw_deg(t)
    c, s = math.cos(math.radians(yaw)), math.sin(math.radians(yaw))
    ax, ay = c * a[0] + s * a[1], -s * a[0] + c * a[1]
    az = a[2] + G
    pitch = math.degrees(math.atan2(ax, az))
    roll = math.degrees(math.atan2(-ay, math.hypot(ax, az)))
    return roll, pitch, yaw


class OnboardAttitude:
    """The stock firmware's estimate, advanced step by step so yaw drift accumulates."""

    def __init__(self, traj: Trajectory, model: AttitudeModel, rng: random.Random) -> None:
        self.traj, self.model, self.rng = traj, model, rng
        self._t = 0.0
        self._drift = 0.0
        self._last_yaw = traj.yaw_deg(0.0)
        self.seq = 0

    def _advance(self, t: float) -> None:
        step = 0.01  # the estimator's drift integrates at 100 Hz here
        while self._t + step <= t:
            self._t += step
            yaw = self.traj.yaw_deg(self._t)
            rate = ((yaw - self._last_yaw + 180.0) % 360.0 - 180.0) / step
            self._last_yaw = yaw
            excess = abs(rate) - self.model.drift_threshold_dps
            if excess > 0:
                self._drift += math.copysign(self.model.drift_gain * excess * step, rate)

    def sample(self, t: float) -> tuple[int, int, float, float, float]:
        """(seq, t_ms, roll, pitch, yaw) as the deck reports it at time t."""
        self._advance(t)
        roll, pitch, yaw = true_attitude(self.traj, t)
        n = self.model.noise_deg
        g = self.rng.gauss
        onboard_yaw = (yaw - self.model.yaw_misalignment_deg + self._drift + g(0, n) + 180.0) % 360.0 - 180.0
        self.seq = (self.seq + 1) & 0xFFFF
        return self.seq, int(t * 1000) & 0xFFFFFFFF, roll + g(0, n), -(pitch + g(0, n)), onboard_yaw
