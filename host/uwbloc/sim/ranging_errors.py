"""Each anchor's ranging errors against the true distance, as running sums (constant memory:
a simulated flight can last hours). Outliers (|error| >= OUTLIER_M, a blocked path) are counted
apart so that bias and spread describe the line-of-sight readings."""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from uwbloc.anchors import AnchorSet

from .arena import Ranging

OUTLIER_M = 0.3


@dataclass
class _Sums:
    readings: int = 0
    outliers: int = 0
    s: float = 0.0
    ss: float = 0.0


class RangingErrors:
    def __init__(self, anchors: AnchorSet, tag_position: Callable[[float], tuple[float, float, float]]) -> None:
        self._where = dict(zip(anchors.ids, anchors.as_tuples()))
        self._tag = tag_position
        self._sums: dict[int, _Sums] = {}
        self.rangings = 0        # every ranging the tag finished
        self.good_rangings = 0   # those with a distance

    def add(self, r: Ranging) -> None:
        self.rangings += 1
        if r.distance_mm <= 0:
            return
        self.good_rangings += 1
        if r.anchor_id not in self._where:
            return
        err = r.distance_mm / 1000 - math.dist(self._tag(r.t), self._where[r.anchor_id])
        s = self._sums.setdefault(r.anchor_id, _Sums())
        s.readings += 1
        if abs(err) >= OUTLIER_M:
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
