"""Ground-truth flight paths, flown at a constant speed along their arc length.

hover: a fixed point. circle: radius r about the centre, in the horizontal plane.
figure8: a lemniscate of Gerono, x = r sin(u), y = r sin(u) cos(u) (width 2r, height r).
waypoints: a centripetal Catmull-Rom spline through the points, flown once, then hover at the
last one. Speeds are the path speed in m/s; yaw is fixed or follows the direction of flight.
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

KINDS = ("hover", "circle", "figure8", "waypoints")
YAW_MODES = ("fixed", "follow")
_DT = 1e-3  # for numerical derivatives of the path


@dataclass(frozen=True)
class TrajectoryConfig:
    kind: str = "figure8"
    center: tuple[float, float, float] = (3.0, 3.0, 1.0)
    radius_m: float = 1.5
    speed_mps: float = 1.0
    points: tuple[tuple[float, float, float], ...] = ()
    yaw: str = "fixed"
    yaw_deg: float = 0.0


class Trajectory:
    """Position, velocity, acceleration and yaw as functions of time."""

    def __init__(self, cfg: TrajectoryConfig) -> None:
        self.cfg = cfg
        self._center = np.asarray(cfg.center, dtype=float)
        if cfg.kind == "hover":
            self._s_table = self._pts = None
            self.length_m = 0.0
            return
        u = np.linspace(0.0, 1.0, 4001)
        pts = self._curve(u)
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        s = np.concatenate([[0.0], np.cumsum(seg)])
        self._u, self._s_table, self._pts = u, s, pts
        self.length_m = float(s[-1])
        self._closed = cfg.kind in ("circle", "figure8")
        # plain-float copies: the medium asks for the position of every frame
        self._s_list = s.tolist()
        self._pt_list = [tuple(p) for p in pts.tolist()]

    def _curve(self, u: np.ndarray) -> np.ndarray:
        cfg, c = self.cfg, self._center
        th = 2 * np.pi * u
        if cfg.kind == "circle":
            return np.stack([c[0] + cfg.radius_m * np.cos(th), c[1] + cfg.radius_m * np.sin(th),
                             np.full_like(u, c[2])], 1)
        if cfg.kind == "figure8":
            return np.stack([c[0] + cfg.radius_m * np.sin(th), c[1] + cfg.radius_m * np.sin(th) * np.cos(th),
                             np.full_like(u, c[2])], 1)
        return _catmull_rom(np.asarray(cfg.points, dtype=float), u)

    def position(self, t: float) -> np.ndarray:
        return np.array(self.position_tuple(t))

    def position_tuple(self, t: float) -> tuple[float, float, float]:
        if self._pts is None:
            c = self._center
            return (float(c[0]), float(c[1]), float(c[2]))
        s = self.cfg.speed_mps * t
        if self._closed:
            s %= self.length_m
        elif s >= self.length_m:
            return self._pt_list[-1]
        table = self._s_list
        i = min(max(bisect.bisect_right(table, s) - 1, 0), len(table) - 2)
        f = (s - table[i]) / (table[i + 1] - table[i])
        a, b = self._pt_list[i], self._pt_list[i + 1]
        return (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2]))

    def velocity(self, t: float) -> tuple[float, float, float]:
        a, b = self.position_tuple(t - _DT), self.position_tuple(t + _DT)
        return ((b[0] - a[0]) / (2 * _DT), (b[1] - a[1]) / (2 * _DT), (b[2] - a[2]) / (2 * _DT))

    def acceleration(self, t: float) -> tuple[float, float, float]:
        # a wider step than velocity: the arc-length table is piecewise linear
        h = 20 * _DT
        a, b, c = self.position_tuple(t - h), self.position_tuple(t), self.position_tuple(t + h)
        return tuple((a[i] - 2 * b[i] + c[i]) / (h * h) for i in range(3))  # type: ignore[return-value]

    def yaw_deg(self, t: float) -> float:
        if self.cfg.yaw == "fixed" or self._pts is None:
            return self.cfg.yaw_deg
        v = self.velocity(t)
        return math.degrees(math.atan2(v[1], v[0]))


def _catmull_rom(points: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Centripetal Catmull-Rom through `points` (no cusps or self-loops within a segment)."""
    p = np.vstack([points[0], points, points[-1]])
    n_seg = len(points) - 1
    out = np.empty((len(u), 3))
    for k, uk in enumerate(u):
        x = min(uk * n_seg, n_seg - 1e-12)
        i = int(x)
        t = x - i
        p0, p1, p2, p3 = p[i], p[i + 1], p[i + 2], p[i + 3]
        t01 = max(float(np.linalg.norm(p1 - p0)) ** 0.5, 1e-6)
        t12 = max(float(np.linalg.norm(p2 - p1)) ** 0.5, 1e-6)
        t23 = max(float(np.linalg.norm(p3 - p2)) ** 0.5, 1e-6)
        m1 = (p2 - p1 + t12 * ((p1 - p0) / t01 - (p2 - p0) / (t01 + t12)))
        m2 = (p2 - p1 + t12 * ((p3 - p2) / t23 - (p3 - p1) / (t12 + t23)))
        a = 2 * (p1 - p2) + m1 + m2
        b = -3 * (p1 - p2) - m1 - m1 - m2
        out[k] = a * t**3 + b * t**2 + m1 * t + p1
    return out
