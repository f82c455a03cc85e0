"""Seed 4.4, fig. 4.5: height from one anchor's range and the solved horizontal position.

z = z_a - sqrt(d_a^2 - dxy^2) when the tag is below the anchor ("below"), + when above. The seed
used it because its anchors were nearly coplanar, which leaves the solver's z poorly fixed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class ZFix:
    z: float
    valid: bool  # False: the range was too short for the horizontal distance; z is the fallback
    clamped: bool = False  # d_a was a little short of dxy: z = z_a (tag level with the anchor)


def z_from_anchor(xy: tuple[float, float], anchor: tuple[float, float, float], d: float, side: str = "below",
                  tolerance_m: float = 0.1, fallback: float | None = None) -> ZFix:
    """Height of the tag from range `d` to `anchor` and the tag's horizontal position `xy`.

    If d < dxy (impossible geometry, from noise or a wrong xy): within `tolerance_m` the tag is
    taken level with the anchor; beyond it `fallback` (e.g. the solver's z) is returned with
    valid=False (z_a if no fallback is given).
    """
    if side not in ("below", "above"):
        raise ValueError(f"zfix side must be 'below' or 'above', not {side!r}")
    dx = xy[0] - anchor[0]
    dy = xy[1] - anchor[1]
    h2 = dx * dx + dy * dy
    under = d * d - h2
    if under >= 0.0 and math.isfinite(under):
        dz = math.sqrt(under)
        return ZFix(anchor[2] - dz if side == "below" else anchor[2] + dz, True)
    if math.isfinite(d) and math.sqrt(h2) - d <= tolerance_m:
        return ZFix(anchor[2], True, clamped=True)
    return ZFix(anchor[2] if fallback is None else fallback, False)
