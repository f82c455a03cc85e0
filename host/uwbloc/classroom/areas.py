"""Flying areas (seed 3.3): the box the teacher lets a student's Crazyflie fly in.

A pose outside its box is flagged, to the student's controller (in every pose it forwards) and on
the dashboard; what to do about it (land, hold) is the controller's decision, as in the seed.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

#: Smallest edge of a box: a box thinner than a Crazyflie is a typing error.
MIN_EDGE_M = 0.1


class AreaError(ValueError):
    """A flying area is unusable (one line)."""


@dataclass(frozen=True)
class Area:
    min: tuple[float, float, float]
    max: tuple[float, float, float]

    def __post_init__(self) -> None:
        lo, hi = self.min, self.max
        if len(lo) != 3 or len(hi) != 3 or not all(math.isfinite(v) for v in (*lo, *hi)):
            raise AreaError(f"flying area {lo} to {hi}: expected two points of three finite coordinates")
        for axis, a, b in zip("xyz", lo, hi):
            if b - a < MIN_EDGE_M:
                raise AreaError(f"flying area: {axis} from {a:g} to {b:g} m; max must exceed min by "
                                f"at least {MIN_EDGE_M:g} m")

    def contains(self, p: Sequence[float]) -> bool:
        lo, hi = self.min, self.max
        return lo[0] <= p[0] <= hi[0] and lo[1] <= p[1] <= hi[1] and lo[2] <= p[2] <= hi[2]

    def to_mapping(self) -> dict[str, list[float]]:
        return {"min": list(self.min), "max": list(self.max)}

    @classmethod
    def from_mapping(cls, d: object, where: str = "area") -> Area:
        if not isinstance(d, dict) or set(d) != {"min", "max"}:
            raise AreaError(f"{where}: expected {{min: [x, y, z], max: [x, y, z]}}")
        pts = []
        for k in ("min", "max"):
            v = d[k]
            if not isinstance(v, (list, tuple)) or len(v) != 3 or \
                    not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
                raise AreaError(f"{where}.{k}: expected [x, y, z] in metres")
            pts.append((float(v[0]), float(v[1]), float(v[2])))
        try:
            return cls(pts[0], pts[1])
        except AreaError as e:
            raise AreaError(f"{where}: {e}") from None


def area_state(area: Area | None, p: Sequence[float]) -> str:
    """inside | outside | none (no area set)."""
    if area is None:
        return "none"
    return "inside" if area.contains(p) else "outside"
