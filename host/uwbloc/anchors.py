"""Anchor positions: the `AnchorSet` type and the anchors file (cfclient's LPS format).

The file is a YAML mapping of integer anchor id to {x, y, z} in metres and nothing else at the
top level, e.g.::

    1: {x: 0.0, y: 0.0, z: 0.3}
    2: {x: 6.0, y: 0.0, z: 2.7}

An anchor may also carry a calibrated `range_bias` mapping next to x, y, z
(range_bias.py, written by `uwbloc calibrate bias`); cfclient reads x, y, z only.

Every problem raises `AnchorFileError` with a one-line message naming the file and the key.
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from uwbloc.fileio import write_text_atomic
from uwbloc.inputs import InputFileError, load_yaml, read_text, yaml_float
from uwbloc.protocol import ID_MAX, MAX_ANCHORS
from uwbloc.range_bias import AnchorBias, RangeBiasError, RangeBiasModel

MIN_ANCHORS = 4  # 3 unknowns plus one for redundancy (and what cfclient's LPS needs)
#: Anchors stand in a room or a hall: a coordinate beyond this is a typo or millimetres.
MAX_COORDINATE_M = 1000.0
_COORDS = ("x", "y", "z")
_RANGE_BIAS = "range_bias"
# Relative spread below which a direction counts as collapsed (coplanar / collinear anchors).
_FLAT_TOLERANCE = 1e-3
# An anchor this many times farther from the rest than they span is a typo, not a room.
_STRAY_RATIO = 20.0


class AnchorFileError(ValueError):
    """An anchors file or mapping is unusable; the message is one line naming what is wrong."""


def anchor_id_problem(anchor_id: object) -> str | None:
    """Why `anchor_id` is not an anchor id (0-255, as the Crazyflie numbers them), or None."""
    # bool is an int subclass; `true: {...}` is not an anchor id.
    if isinstance(anchor_id, bool) or not isinstance(anchor_id, int):
        return f"anchor id {anchor_id!r} is not an integer"
    if not 0 <= anchor_id <= ID_MAX:
        return f"anchor id {anchor_id} is outside 0-{ID_MAX}"
    return None


@dataclass(frozen=True, eq=False)
class AnchorSet:
    """Anchor ids and their positions (metres), in one fixed order used by every array."""

    ids: tuple[int, ...]
    positions: np.ndarray  # (N, 3) float64, read-only
    range_bias: RangeBiasModel | None = None  # calibrated range bias of some anchors, at these positions
    _index: dict[int, int] = field(init=False, repr=False)
    _tuples: tuple[tuple[float, float, float], ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        pos = np.array(self.positions, dtype=float).reshape(-1, 3)
        if len(self.ids) != pos.shape[0]:
            raise ValueError(f"AnchorSet: {len(self.ids)} ids but {pos.shape[0]} positions")
        if len(set(self.ids)) != len(self.ids):
            raise ValueError(f"AnchorSet: duplicate ids in {self.ids}")
        pos.setflags(write=False)  # frozen means frozen, arrays included
        object.__setattr__(self, "ids", tuple(int(i) for i in self.ids))
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "_index", {a: k for k, a in enumerate(self.ids)})
        # Plain-float copy for the scalar solver, which is faster without numpy for N <= 16.
        object.__setattr__(self, "_tuples", tuple((float(p[0]), float(p[1]), float(p[2])) for p in pos))
        rb = self.range_bias
        if rb is not None and not all(a in self._index and np.array_equal(rb.positions[k], pos[self._index[a]])
                                      for k, a in enumerate(rb.ids)):
            raise ValueError(f"AnchorSet: the range-bias model's anchors {list(rb.ids)} are not these anchors")

    def __len__(self) -> int:
        return len(self.ids)

    def __contains__(self, anchor_id: object) -> bool:
        return anchor_id in self._index

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, AnchorSet):
            return NotImplemented
        return (self.ids == other.ids and bool(np.array_equal(self.positions, other.positions))
                and self.range_bias == other.range_bias)

    def __hash__(self) -> int:
        return hash((self.ids, self.positions.tobytes(), self.range_bias))

    def index(self, anchor_id: int) -> int:
        """Row of `anchor_id` in `positions`; KeyError names the id if it is unknown."""
        try:
            return self._index[anchor_id]
        except KeyError:
            raise KeyError(f"anchor {anchor_id} is not in the anchor set {list(self.ids)}") from None

    def position(self, anchor_id: int) -> np.ndarray:
        return self.positions[self.index(anchor_id)]

    def as_tuples(self) -> tuple[tuple[float, float, float], ...]:
        return self._tuples

    def to_mapping(self) -> dict[int, dict[str, float]]:
        return {a: {c: float(v) for c, v in zip(_COORDS, p)} for a, p in zip(self.ids, self.positions)}

    @classmethod
    def from_mapping(cls, mapping: Mapping[int, Iterable[float]]) -> AnchorSet:
        """Build from {id: (x, y, z)} without file validation (for code and tests)."""
        ids = tuple(sorted(mapping))
        return cls(ids, np.array([list(mapping[i]) for i in ids], dtype=float))


def load_anchors(path: str | Path) -> AnchorSet:
    """Read and validate an anchors file (see the module docstring for the format)."""
    path = Path(path)
    try:
        text = read_text(path, "anchors file")
    except InputFileError as e:
        raise AnchorFileError(str(e)) from None
    return parse_anchors_text(text, str(path))


def parse_anchors_text(text: str, source: str = "anchors") -> AnchorSet:
    """The text of an anchors file (e.g. uploaded to the dashboard); `source` names it in errors."""
    try:
        data = load_yaml(text, source)
    except InputFileError as e:
        raise AnchorFileError(str(e)) from None
    return parse_anchors(data, source)


def parse_anchors(mapping: Any, source: str = "anchors") -> AnchorSet:
    """Validate an already-loaded anchors mapping; `source` prefixes every error message."""
    if not isinstance(mapping, Mapping):
        kind = "empty" if mapping is None else type(mapping).__name__
        raise AnchorFileError(f"{source}: expected a mapping of anchor id to {{x, y, z}}, got {kind}")
    rows: dict[int, tuple[float, float, float]] = {}
    biases: dict[int, Any] = {}
    for key, value in mapping.items():
        problem = anchor_id_problem(key)
        if problem is not None:
            raise AnchorFileError(f"{source}: {problem}")
        if not isinstance(value, Mapping):
            raise AnchorFileError(f"{source}: anchor {key}: expected {{x, y, z}}, got {type(value).__name__}")
        missing = [c for c in _COORDS if c not in value]
        if missing:
            raise AnchorFileError(f"{source}: anchor {key}: missing coordinate {', '.join(missing)}")
        extra = [str(k) for k in value if k not in _COORDS and k != _RANGE_BIAS]
        if extra:
            raise AnchorFileError(f"{source}: anchor {key}: unexpected key {', '.join(extra)} "
                                  f"(only x, y, z and {_RANGE_BIAS})")
        if _RANGE_BIAS in value:
            biases[key] = value[_RANGE_BIAS]
        coords = []
        for c in _COORDS:
            v = value[c]
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise AnchorFileError(f"{source}: anchor {key}.{c}: {v!r} is not a number")
            if not math.isfinite(v):
                raise AnchorFileError(f"{source}: anchor {key}.{c}: {v!r} is not finite")
            if abs(v) > MAX_COORDINATE_M:
                raise AnchorFileError(f"{source}: anchor {key}.{c}: {v!r} m is beyond +-{MAX_COORDINATE_M:g} m "
                                      "(positions are in metres)")
            coords.append(float(v))
        rows[key] = (coords[0], coords[1], coords[2])
    if len(rows) < MIN_ANCHORS:
        raise AnchorFileError(f"{source}: {len(rows)} anchors, at least {MIN_ANCHORS} are needed")
    if len(rows) > MAX_ANCHORS:
        raise AnchorFileError(f"{source}: {len(rows)} anchors, a tag ranges at most {MAX_ANCHORS}")
    anchors = AnchorSet.from_mapping(rows)
    return anchors if not biases else AnchorSet(anchors.ids, anchors.positions, _range_bias(biases, rows, source))


def _range_bias(biases: dict[int, Any], rows: Mapping[int, tuple[float, float, float]],
                source: str) -> RangeBiasModel:
    try:
        terms = {a: AnchorBias.from_mapping(m, f"anchor {a}.{_RANGE_BIAS}") for a, m in biases.items()}
    except RangeBiasError as e:
        raise AnchorFileError(f"{source}: {e}") from None
    return RangeBiasModel.from_terms(terms, rows)


def save_anchors(path: str | Path, anchors: AnchorSet, header: str = "") -> None:
    """Write `anchors` in cfclient's format (round-trips through `load_anchors`), atomically;
    `header`: comment lines to put first. What `load_anchors` would refuse (a position beyond a
    room, a range-bias term no anchor has) is refused here, with nothing written."""
    rb = anchors.range_bias
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    for a, p in sorted(zip(anchors.ids, anchors.positions)):
        bias = rb.of(a) if rb is not None else None
        extra = "" if bias is None else f", {_RANGE_BIAS}: {_flow(bias.to_mapping())}"
        lines.append(f"{a}: {{x: {_yaml_number(p[0])}, y: {_yaml_number(p[1])}, z: {_yaml_number(p[2])}{extra}}}")
    text = "\n".join(lines) + "\n"
    parse_anchors(load_yaml(text, str(path)), f"{path} (not written)")
    write_text_atomic(path, text)  # never half an anchors file


def _yaml_number(v: float) -> str:
    """A coordinate as YAML; a non-finite one too, for the check before writing to name it."""
    if math.isfinite(v):
        return yaml_float(v)
    return ".nan" if math.isnan(v) else (".inf" if v > 0 else "-.inf")


def _flow(mapping: Mapping[str, Any]) -> str:
    """A flat YAML flow mapping of numbers and [lo, hi] pairs, on one line (numbers as yaml_float
    writes them: read back alike by YAML 1.1 and 1.2)."""
    def value(v: Any) -> str:
        return f"[{', '.join(_yaml_number(x) for x in v)}]" if isinstance(v, (list, tuple)) else _yaml_number(v)
    return "{" + ", ".join(f"{k}: {value(v)}" for k, v in mapping.items()) + "}"


def flat_dimension(positions: np.ndarray) -> tuple[int, np.ndarray]:
    """Number of directions the points really span (0-3) and the unit normal of the weakest one.

    Uses the singular values of the centred positions relative to the largest, so the answer
    does not depend on the room's size.
    """
    pos = np.asarray(positions, dtype=float)
    if pos.shape[0] < 2:
        return 0, np.array([0.0, 0.0, 1.0])
    centred = pos - pos.mean(axis=0)
    _, s, vt = np.linalg.svd(centred, full_matrices=True)
    s = np.concatenate([s, np.zeros(3 - s.size)])
    if s[0] == 0.0:
        return 0, vt[-1]
    rank = int(np.sum(s > _FLAT_TOLERANCE * s[0]))
    return rank, vt[-1]


def _check_no_stray(anchors: AnchorSet) -> None:
    """One anchor far away from all the others (a typo) makes them look flat or collinear next to
    it; name it instead."""
    pos = anchors.positions
    for k, a in enumerate(anchors.ids):
        others = np.delete(pos, k, axis=0)
        near = float(np.min(np.linalg.norm(others - pos[k], axis=1)))
        span = float(np.max(np.linalg.norm(others[:, None, :] - others[None, :, :], axis=2)))
        if near > _STRAY_RATIO * max(span, 1.0):
            raise AnchorFileError(f"anchors: anchor {a} is {near:.0f} m from the nearest other anchor, while the "
                                  f"others lie within {span:.1f} m of each other: a typo in its position?")


def check_geometry(anchors: AnchorSet, solve_z: bool) -> None:
    """Raise AnchorFileError if the anchors cannot fix a position.

    Solving x, y, z needs anchors that are not all in one plane (else z is mirrored about that
    plane and unobservable in it); solving x, y only needs them not all on one line in plan view.
    """
    need = 4 if solve_z else 3
    if len(anchors) < need:
        raise AnchorFileError(f"anchors: {len(anchors)} anchors, at least {need} are needed")
    pos = anchors.positions if solve_z else anchors.positions[:, :2]
    rank, normal = flat_dimension(pos if solve_z else np.c_[pos, np.zeros(len(pos))])
    ids = ", ".join(str(a) for a in anchors.ids)
    if rank < (3 if solve_z else 2):
        _check_no_stray(anchors)  # flat only next to one anchor far away: name that one
    if solve_z and rank < 3:
        shape = "coplanar" if rank == 2 else "collinear"
        n = ", ".join(f"{c:.2f}" for c in normal)
        raise AnchorFileError(
            f"anchors: all anchors ({ids}) are {shape} (normal [{n}]); z cannot be solved: "
            "move one out of the plane or fix z (solve_z: false / zfix)"
        )
    if not solve_z and rank < 2:
        raise AnchorFileError(f"anchors: all anchors ({ids}) are collinear in plan view; x, y cannot be solved")
