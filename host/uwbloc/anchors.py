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
import yaml

from uwbloc.fileio import write_text_atomic
from uwbloc.protocol import ID_MAX, MAX_ANCHORS
from uwbloc.range_bias import AnchorBias, RangeBiasError, RangeBiasModel

MIN_ANCHORS = 4  # 3 unknowns plus one for redundancy (and what cfclient's LPS needs)
_COORDS = ("x", "y", "z")
_RANGE_BIAS = "range_bias"
# Relative spread below which a direction counts as collapsed (coplanar / collinear anchors).
_FLAT_TOLERANCE = 1e-3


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


class _DuplicateCheckingLoader(yaml.SafeLoader):
    """SafeLoader that refuses duplicate mapping keys (PyYAML silently keeps the last one)."""


def _construct_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode, deep: bool = False) -> dict:
    loader.flatten_mapping(node)
    seen: dict[Any, int] = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=True)
        try:
            hash(key)
        except TypeError:
            raise AnchorFileError(f"line {key_node.start_mark.line + 1}: unhashable key") from None
        if key in seen:
            raise _DuplicateKey(key, seen[key], key_node.start_mark.line + 1)
        seen[key] = key_node.start_mark.line + 1
    return loader.construct_mapping(node, deep=deep)


class _DuplicateKey(Exception):
    def __init__(self, key: Any, first_line: int, line: int) -> None:
        super().__init__(key, first_line, line)
        self.key, self.first_line, self.line = key, first_line, line


_DuplicateCheckingLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping
)


def load_anchors(path: str | Path) -> AnchorSet:
    """Read and validate an anchors file (see the module docstring for the format)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else type(exc).__name__
        raise AnchorFileError(f"{path}: cannot read anchors file ({reason})") from None
    try:
        data = yaml.load(text, Loader=_DuplicateCheckingLoader)
    except _DuplicateKey as dup:
        raise AnchorFileError(
            f"{path}: line {dup.line}: duplicate key {dup.key!r} (first at line {dup.first_line})"
        ) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"line {mark.line + 1}: " if mark is not None else ""
        raise AnchorFileError(f"{path}: {where}YAML syntax error: {exc.problem or exc}") from None
    except yaml.YAMLError as exc:
        raise AnchorFileError(f"{path}: YAML error: {str(exc).splitlines()[0]}") from None
    return parse_anchors(data, str(path))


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
    `header`: comment lines to put first."""
    rb = anchors.range_bias
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    for a, p in sorted(zip(anchors.ids, anchors.positions)):
        bias = rb.of(a) if rb is not None else None
        extra = "" if bias is None else f", {_RANGE_BIAS}: {_flow(bias.to_mapping())}"
        lines.append(f"{a}: {{x: {float(p[0])!r}, y: {float(p[1])!r}, z: {float(p[2])!r}{extra}}}")
    write_text_atomic(path, "\n".join(lines) + "\n")


def _flow(mapping: Mapping[str, Any]) -> str:
    """A flat YAML flow mapping of numbers and [lo, hi] pairs, on one line."""
    def value(v: Any) -> str:
        return f"[{', '.join(repr(float(x)) for x in v)}]" if isinstance(v, (list, tuple)) else repr(float(v))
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
    if solve_z and rank < 3:
        shape = "coplanar" if rank == 2 else "collinear"
        n = ", ".join(f"{c:.2f}" for c in normal)
        raise AnchorFileError(
            f"anchors: all anchors ({ids}) are {shape} (normal [{n}]); z cannot be solved: "
            "move one out of the plane or fix z (solve_z: false / zfix)"
        )
    if not solve_z and rank < 2:
        raise AnchorFileError(f"anchors: all anchors ({ids}) are collinear in plan view; x, y cannot be solved")
