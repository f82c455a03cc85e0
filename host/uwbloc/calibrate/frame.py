"""Moving an anchor set's coordinate frame (seed 4.2, "Customisation"): the mirror through the
xy-plane that settles the z ambiguity, per-coordinate offsets, and the transform of any positions
into the reference frame that three of them define (to compare a calibration with truth)."""
from __future__ import annotations

import numpy as np

from uwbloc.anchors import AnchorSet

from .errors import CalibrationError

_MIRROR = np.array([1.0, 1.0, -1.0])


def mirrored(anchors: AnchorSet) -> AnchorSet:
    """Every anchor mirrored through the xy-plane (z -> -z); a range-bias model follows."""
    return _moved(anchors, anchors.positions * _MIRROR, mirror_z=True)


def shifted(anchors: AnchorSet, offset: tuple[float, float, float]) -> AnchorSet:
    """Every anchor moved by `offset` (dx, dy, dz), e.g. to put the floor at z = 0."""
    return _moved(anchors, anchors.positions + np.asarray(offset, dtype=float))


def _moved(anchors: AnchorSet, positions: np.ndarray, mirror_z: bool = False) -> AnchorSet:
    rb = anchors.range_bias
    moved = rb.moved(dict(zip(anchors.ids, positions)), mirror_z) if rb is not None else None
    return AnchorSet(anchors.ids, positions, moved)


def should_mirror(positions: dict[int, np.ndarray], above: tuple[int, ...]) -> tuple[bool, str]:
    """Mirror so that the anchors known to be above the reference plane are; or, told nothing,
    so that the anchor farthest from the plane is above it (the frame's convention)."""
    if above:
        unknown = [a for a in above if a not in positions]
        if unknown:
            raise CalibrationError(f"--above: anchor {unknown[0]} was not located")
        z = sum(float(positions[a][2]) for a in above)
        flip = z < 0
        names = ", ".join(str(a) for a in above)
        below = [a for a in above if positions[a][2] * (-1 if flip else 1) < 0]
        why = f"anchors {names} above the reference plane (--above)"
        if below:
            why += f"; anchor {below[0]} still below it: check --above"
        return flip, why
    if not positions:
        return False, "no anchor to choose by"
    far = max(positions, key=lambda a: abs(float(positions[a][2])))
    return bool(positions[far][2] < 0), (f"anchor {far}, the farthest from the reference plane, above it "
                                          "(a convention: --above or --mirror to choose)")


def to_frame(points: np.ndarray, p1: np.ndarray, p2: np.ndarray, p3: np.ndarray) -> np.ndarray:
    """Points (n, 3) in the frame where p1 is the origin, p3 lies on +x and p2 in the xy-plane
    with y > 0 (right-handed: z = x cross y)."""
    ex = p3 - p1
    ex = ex / np.linalg.norm(ex)
    v = p2 - p1
    ey = v - (v @ ex) * ex
    ey = ey / np.linalg.norm(ey)
    ez = np.cross(ex, ey)
    rot = np.vstack([ex, ey, ez])
    return (np.asarray(points, dtype=float) - p1) @ rot.T
