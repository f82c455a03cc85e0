"""Whether a self-localization's readings and result can describe a real room (to say so
instead of guessing). A DW1000 ranges a few hundred metres at most (its datasheet gives some
290 m line of sight at 110 kbps), an antenna-delay error is centimetres (a few tens of 15.65 ps
ticks), anchors cannot share a point, and the solved positions must reproduce the measured
distances. Readings beyond the range are dropped and named; a result that fails the rest ends
the calibration with the reason instead of an anchors file."""
from __future__ import annotations

from collections.abc import Iterable
from itertools import combinations

import numpy as np

from .pairs import Pair, Reading
from .solve import Calibration

#: No UWB reading between anchors is longer than this (the DW1000's range, with margin).
MAX_RANGE_M = 300.0
#: An antenna-delay offset beyond this is not an antenna delay (typical errors: centimetres).
MAX_OFFSET_M = 1.0
#: Two anchors closer than this are one place: the distances describe no room.
MIN_SEPARATION_M = 0.05
#: A pair the solution misses by more than this: no placement fits the distances.
MAX_RESIDUAL_M = 1.0


def in_range(readings: Iterable[Reading]) -> tuple[list[Reading], dict[Pair, int]]:
    """The readings a DW1000 can make, and the count of impossible ones per pair."""
    kept: list[Reading] = []
    dropped: dict[Pair, int] = {}
    for r in readings:
        if 0 < r.distance_m <= MAX_RANGE_M:
            kept.append(r)
        else:
            dropped[r.pair] = dropped.get(r.pair, 0) + 1
    return kept, dropped


def dropped_note(dropped: dict[Pair, int]) -> str | None:
    if not dropped:
        return None
    pairs = ", ".join(f"{a}-{b} ({n})" for (a, b), n in sorted(dropped.items()))
    return f"readings beyond the {MAX_RANGE_M:g} m a DW1000 can range were dropped: pairs {pairs}"


def problem(cal: Calibration) -> str | None:
    """Why the calibration cannot be a room, in one line; None when it can."""
    ids = list(cal.anchors.ids)
    for a, res in sorted(cal.results.items()):
        if abs(res.offset_m) > MAX_OFFSET_M:
            return (f"anchor {a} would need an antenna-delay offset of {res.offset_m * 100:+.0f} cm (real ones are "
                    f"centimetres): the distances are not those of a room; check the pairs above")
    pos = {a: cal.anchors.position(a) for a in ids}
    for a, b in combinations(ids, 2):
        gap = float(np.linalg.norm(pos[a] - pos[b]))
        if gap < MIN_SEPARATION_M:
            return (f"anchors {a} and {b} come out {gap * 100:.1f} cm apart: the distances do not describe "
                    "separate anchors; check the pairs above")
    worst = max(cal.residuals_m.items(), key=lambda kv: abs(kv[1]), default=None)
    if worst is not None and abs(worst[1]) > MAX_RESIDUAL_M:
        (a, b), off = worst
        return (f"no placement of the anchors fits the distances: pair {a}-{b} is off by {off:+.2f} m "
                f"(more than {MAX_RESIDUAL_M:g} m); check the pairs above")
    return None
