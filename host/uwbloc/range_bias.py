"""Per-anchor range bias: how much longer than the true distance an anchor's readings are, as a
function of where the tag is seen from the anchor (docs/calibration.md, "Range bias").

    bias = const + a sin(el) + b sin^2(el) + c cos(el) cos(az) + d cos(el) sin(az) + s * distance

el and az are the elevation and azimuth of the tag seen from the anchor in the room frame (el > 0:
the tag is above the anchor; az from +x towards +y). The constant is the antenna delays (the
anchor's and the tag's), the angle terms the antennas' pattern, s a distance-proportional error.
`uwbloc calibrate bias` fits the terms against motion-capture truth; the host subtracts the
predicted bias from every reading (`estimate.localizer.debias`). Elevations and distances outside what the fit saw
are clamped to its range, so a term never extrapolates.

The model travels with the anchors file: each anchor may carry a `range_bias` mapping next to
x, y, z (`AnchorBias.to_mapping`), which cfclient ignores.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np


# Coefficient names as they appear in the anchors file, in the column order of `features`.
TERMS: tuple[str, ...] = ("const_m", "sin_el_m", "sin2_el_m", "cos_el_cos_az_m", "cos_el_sin_az_m", "range_scale")
TERM_LABELS: dict[str, str] = {
    "const_m": "const", "sin_el_m": "sin(el)", "sin2_el_m": "sin^2(el)", "cos_el_cos_az_m": "cos(el)cos(az)",
    "cos_el_sin_az_m": "cos(el)sin(az)", "range_scale": "distance",
}
_ELEVATION_TERMS = frozenset({"sin_el_m", "sin2_el_m", "cos_el_cos_az_m", "cos_el_sin_az_m"})
_FULL_ELEVATION = (-90.0, 90.0)
_FULL_DISTANCE = (0.0, math.inf)
_SUPPORT_KEYS = ("elevation_deg", "distance_m")


class RangeBiasError(ValueError):
    """A `range_bias` mapping is unusable; the message names the key."""


@dataclass(frozen=True)
class AnchorBias:
    """One anchor's bias terms (metres; range_scale in metres per metre of distance) and the
    elevations (degrees) and distances (metres) the fit saw; outside them the inputs are clamped."""

    const_m: float = 0.0
    sin_el_m: float = 0.0
    sin2_el_m: float = 0.0
    cos_el_cos_az_m: float = 0.0
    cos_el_sin_az_m: float = 0.0
    range_scale: float = 0.0
    elevation_deg: tuple[float, float] = _FULL_ELEVATION
    distance_m: tuple[float, float] = _FULL_DISTANCE

    def __post_init__(self) -> None:
        # A support only matters to the terms that use it; without them it is the full range,
        # so that equal models compare equal whatever the fit saw.
        if not any(getattr(self, t) != 0.0 for t in _ELEVATION_TERMS):
            object.__setattr__(self, "elevation_deg", _FULL_ELEVATION)
        if self.range_scale == 0.0:
            object.__setattr__(self, "distance_m", _FULL_DISTANCE)
        object.__setattr__(self, "elevation_deg", tuple(float(v) for v in self.elevation_deg))
        object.__setattr__(self, "distance_m", tuple(float(v) for v in self.distance_m))

    def coefficients(self) -> np.ndarray:
        return np.array([getattr(self, t) for t in TERMS], dtype=float)

    @property
    def terms(self) -> tuple[str, ...]:
        """The terms in use (non-zero coefficients)."""
        return tuple(t for t in TERMS if getattr(self, t) != 0.0)

    def describe(self) -> str:
        """e.g. '-21.3 cm +2.1 sin(el)' (every coefficient in cm; distance in cm per m)."""
        parts = [f"{getattr(self, t) * 100:+.1f}" + ("" if t == "const_m" else f" {TERM_LABELS[t]}")
                 for t in self.terms]
        return " ".join(parts) + " cm" if parts else "0"

    def to_mapping(self) -> dict[str, Any]:
        """The anchors file's `range_bias` mapping: the terms in use and the support they need."""
        out: dict[str, Any] = {t: round(float(getattr(self, t)), 5) for t in self.terms}
        if self.elevation_deg != _FULL_ELEVATION:
            out["elevation_deg"] = [round(float(v), 2) for v in self.elevation_deg]
        if self.distance_m != _FULL_DISTANCE:
            out["distance_m"] = [round(float(v), 3) for v in self.distance_m]
        return out

    @classmethod
    def from_mapping(cls, mapping: Any, where: str) -> AnchorBias:
        if not isinstance(mapping, Mapping):
            raise RangeBiasError(f"{where}: expected a mapping of terms ({', '.join(TERMS)}), "
                                 f"got {type(mapping).__name__}")
        values: dict[str, Any] = {}
        for key, v in mapping.items():
            if key in TERMS:
                values[key] = _number(v, f"{where}.{key}")
                if key != "range_scale" and abs(values[key]) > 5.0:
                    raise RangeBiasError(f"{where}.{key}: {v!r} m is not a plausible range bias (|bias| <= 5 m)")
            elif key in _SUPPORT_KEYS:
                values[key] = _interval(v, f"{where}.{key}", *(_FULL_ELEVATION if key == "elevation_deg"
                                                               else _FULL_DISTANCE))
            else:
                raise RangeBiasError(f"{where}: unknown key {key!r} (terms: {', '.join(TERMS)}; "
                                     f"supports: {', '.join(_SUPPORT_KEYS)})")
        if "range_scale" in values and abs(values["range_scale"]) > 0.5:
            raise RangeBiasError(f"{where}.range_scale: {values['range_scale']!r} is not plausible (|scale| <= 0.5)")
        return cls(**values)


def _number(v: Any, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise RangeBiasError(f"{where}: {v!r} is not a finite number")
    return float(v)


def _interval(v: Any, where: str, lo_limit: float, hi_limit: float) -> tuple[float, float]:
    if not isinstance(v, Sequence) or isinstance(v, str) or len(v) != 2:
        raise RangeBiasError(f"{where}: expected [low, high], got {v!r}")
    lo, hi = _number(v[0], where), _number(v[1], where)
    if not lo_limit <= lo <= hi <= hi_limit:
        raise RangeBiasError(f"{where}: [{lo}, {hi}] is not an interval within [{lo_limit}, {hi_limit}]")
    return lo, hi


def geometry(anchor_positions: np.ndarray, tag_positions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Elevation (rad), azimuth (rad) and distance (m) of each tag position seen from its anchor.
    Both arguments broadcast: (N, 3) with (N, 3) or (3,)."""
    v = np.asarray(tag_positions, dtype=float) - np.asarray(anchor_positions, dtype=float)
    horizontal = np.hypot(v[..., 0], v[..., 1])
    return np.arctan2(v[..., 2], horizontal), np.arctan2(v[..., 1], v[..., 0]), np.hypot(horizontal, v[..., 2])


def features(offsets: np.ndarray, limits: np.ndarray | None = None) -> np.ndarray:
    """(N, len(TERMS)) design matrix, columns in TERMS order, of the tag-minus-anchor vectors
    `offsets` (N, 3). The angles come straight from the vector (sin(el) = z / d, cos(el) cos(az)
    = x / d, ...): no trigonometry on the 15 ms path. limits (N, 4): sin(el) low, high and
    distance low, high to clamp to (the fit's support)."""
    v = np.asarray(offsets, dtype=float)
    sq = v * v
    horizontal2 = sq[:, 0] + sq[:, 1]
    d = np.sqrt(horizontal2 + sq[:, 2])
    s = v[:, 2] / np.maximum(d, 1e-12)
    if limits is not None:  # minimum(maximum()) is clip, at half its cost on a few elements
        s = np.minimum(np.maximum(s, limits[:, 0]), limits[:, 1])
        d = np.minimum(np.maximum(d, limits[:, 2]), limits[:, 3])
    # cos(el) over the horizontal distance turns (x, y) into (cos(el) cos(az), cos(el) sin(az)).
    per_h = np.sqrt((1.0 - s * s) / np.maximum(horizontal2, 1e-24))
    x = np.empty((len(s), len(TERMS)))
    x[:, 0] = 1.0
    x[:, 1] = s
    x[:, 2] = s * s
    x[:, 3] = v[:, 0] * per_h
    x[:, 4] = v[:, 1] * per_h
    x[:, 5] = d
    return x


# What _bind caches per order of anchor ids: positions, coefficients, limits, constants, and
# whether only the constants are non-zero.
_Bound = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool]


@dataclass(frozen=True, eq=False)
class RangeBiasModel:
    """The bias terms of some anchors (others have none) and those anchors' positions, which the
    angles are measured from (the anchors file's)."""

    ids: tuple[int, ...]
    positions: np.ndarray  # (N, 3)
    anchors: tuple[AnchorBias, ...]
    _index: dict[int, int] = field(init=False, repr=False)
    _bound: dict[bytes, _Bound] = field(init=False, repr=False)  # per order of anchor ids, see _bind

    def __post_init__(self) -> None:
        pos = np.array(self.positions, dtype=float).reshape(-1, 3)
        if not len(self.ids) == len(pos) == len(self.anchors):
            raise ValueError(f"RangeBiasModel: {len(self.ids)} ids, {len(pos)} positions, {len(self.anchors)} terms")
        pos.setflags(write=False)
        object.__setattr__(self, "ids", tuple(int(i) for i in self.ids))
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "anchors", tuple(self.anchors))
        object.__setattr__(self, "_index", {a: k for k, a in enumerate(self.ids)})
        object.__setattr__(self, "_bound", {})

    def _bind(self, anchor_ids: np.ndarray) -> _Bound:
        """Positions, coefficients, limits and constants in the order of `anchor_ids` (anchors
        without terms get zeros), and whether only constants are non-zero; cached per order."""
        key = anchor_ids.tobytes()
        bound = self._bound.get(key)
        if bound is None:
            none = AnchorBias()
            terms = [self.of(int(a)) or none for a in anchor_ids]
            pos = np.array([self.positions[self._index[int(a)]] if int(a) in self._index else (0.0, 0.0, 0.0)
                            for a in anchor_ids], dtype=float).reshape(-1, 3)
            coef = np.array([b.coefficients() for b in terms]).reshape(-1, len(TERMS))
            limits = np.array([(math.sin(math.radians(b.elevation_deg[0])), math.sin(math.radians(b.elevation_deg[1])),
                                *b.distance_m) for b in terms]).reshape(-1, 4)
            bound = (pos, coef, limits, coef[:, 0].copy(), not coef[:, 1:].any())
            if len(self._bound) < 64:  # batches come in a handful of id orders
                self._bound[key] = bound
        return bound

    @classmethod
    def from_terms(cls, terms: Mapping[int, AnchorBias], positions: Mapping[int, Sequence[float]]) -> RangeBiasModel:
        ids = tuple(sorted(terms))
        return cls(ids, np.array([list(positions[a]) for a in ids], dtype=float).reshape(-1, 3),
                   tuple(terms[a] for a in ids))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, RangeBiasModel):
            return NotImplemented
        return self.ids == other.ids and self.anchors == other.anchors and bool(np.array_equal(self.positions,
                                                                                               other.positions))

    def __hash__(self) -> int:
        return hash((self.ids, self.anchors, self.positions.tobytes()))

    def of(self, anchor_id: int) -> AnchorBias | None:
        k = self._index.get(anchor_id)
        return None if k is None else self.anchors[k]

    def bias_m(self, anchor_ids: Sequence[int] | np.ndarray, tag_position: np.ndarray | None) -> np.ndarray:
        """The predicted bias of a reading from each anchor in `anchor_ids` (0 for anchors
        without terms). tag_position: (3,) for all of them, (N, 3) one per reading, or None when
        the position is not known yet: the constant terms only."""
        pos, coef, limits, const, constant_only = self._bind(np.asarray(anchor_ids, dtype=np.int64).reshape(-1))
        if tag_position is None or constant_only:
            return const.copy()
        tag = np.asarray(tag_position, dtype=float)
        if not np.all(np.isfinite(tag)):
            return const.copy()
        return np.asarray(np.einsum("ij,ij->i", features(tag - pos, limits), coef))

    def moved(self, positions: Mapping[int, Sequence[float]], mirror_z: bool = False) -> RangeBiasModel:
        """The same terms for anchors that moved (`anchors offset`); mirror_z: the frame was
        mirrored through the xy-plane, which turns every elevation upside down."""
        out = []
        for b in self.anchors:
            if mirror_z:
                lo, hi = b.elevation_deg
                b = dataclasses.replace(b, sin_el_m=-b.sin_el_m, elevation_deg=(-hi, -lo))
            out.append(b)
        return RangeBiasModel(self.ids, np.array([list(positions[a]) for a in self.ids], dtype=float).reshape(-1, 3),
                              tuple(out))

    def describe(self) -> str:
        """One line: which anchors carry which terms."""
        used = sorted({t for b in self.anchors for t in b.terms}, key=TERMS.index)
        terms = ", ".join(TERM_LABELS[t] for t in used) or "all zero"
        return f"anchors {', '.join(str(a) for a in self.ids)}: {terms}"

