"""`--start X Y Z`: the take-off point a TDoA localizer starts from (replay --tdoa, run --mode tdoa)."""
from __future__ import annotations

import math
from typing import Any

from uwbloc.anchors import MAX_COORDINATE_M

from .errors import UserError


def add_start_argument(p: Any, help_text: str) -> None:
    p.add_argument("--start", nargs=3, type=float, metavar=("X", "Y", "Z"), help=help_text)


def start_point(values: list[float] | None) -> tuple[float, float, float] | None:
    if values is None:
        return None
    if not all(math.isfinite(v) for v in values):
        raise UserError(f"--start {' '.join(map(str, values))}: not finite")
    if any(abs(v) > MAX_COORDINATE_M for v in values):
        raise UserError(f"--start {' '.join(f'{v:g}' for v in values)}: beyond +-{MAX_COORDINATE_M:g} m "
                        "(a room, in metres)")
    return float(values[0]), float(values[1]), float(values[2])
