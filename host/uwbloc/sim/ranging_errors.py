"""Each anchor's ranging errors against the true distance (to where the anchor truly is: it may
have moved), as running sums (constant memory: a simulated flight can last hours). Readings of a
blocked path are counted apart so that bias and spread describe the line-of-sight readings:
blocked by the channel's own record of the link when there is one, else |error| >= OUTLIER_M."""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from .arena import Ranging

OUTLIER_M = 0.3


@dataclass
class _Sums:
    readings: int = 0
    outliers: int = 0
    s: float = 0.0
    ss: float = 0.0


class RangingErrors:
    def __init__(self, anchor_position: Callable[[int, float], tuple[float, float, float]],
                 tag_position: Callable[[float], tuple[float, float, float]],
                 blocked: Callable[[int], bool] | None = None) -> None:
        """anchor_position(id, t) and tag_position(t): the truth; blocked(id): the tag's link to
        that anchor is in an NLOS episode now (asked as each ranging ends)."""
        self._where = anchor_position
        self._tag = tag_position
        self._blocked = blocked
        self._sums: dict[int, _Sums] = {}
        self.rangings = 0        # every ranging the tag finished
        self.good_rangings = 0   # those with a distance

    def add(self, r: Ranging) -> None:
        self.rangings += 1
        if r.distance_mm <= 0:
            return
        self.good_rangings += 1
        try:
            where = self._where(r.anchor_id, r.t)
        except KeyError:  # a frame of a device that is no anchor of the room
            return
        err = r.distance_mm / 1000 - math.dist(self._tag(r.t), where)
        s = self._sums.setdefault(r.anchor_id, _Sums())
        s.readings += 1
        if self._blocked(r.anchor_id) if self._blocked is not None else abs(err) >= OUTLIER_M:
            s.outliers += 1
        else:
            s.s += err
            s.ss += err * err

    def stats(self, anchor_id: int) -> dict[str, float | None]:
        """bias_m and std_m of the line-of-sight readings, outlier_share of all; None without data."""
        s = self._sums.get(anchor_id)
        if s is None or s.readings == 0:
            return {"bias_m": None, "std_m": None, "outlier_share": None}
        inliers = s.readings - s.outliers
        mean = s.s / inliers if inliers else None
        std = math.sqrt(max(s.ss / inliers - mean * mean, 0.0)) if mean is not None else None
        return {"bias_m": mean, "std_m": std, "outlier_share": s.outliers / s.readings}
