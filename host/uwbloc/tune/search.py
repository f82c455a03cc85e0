"""Coordinate search in log space: sweep one parameter at a time over multiplicative steps,
move to the best, and repeat passes until a whole pass moves nothing. Cheap (tens of
evaluations), needs no gradients, and its last pass is a profile of the error along each
parameter at the chosen point, which is what the tuning figure shows."""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from .evaluate import Score
from .params import Param, ratio_steps

#: Steps tried around the current value of each parameter in every pass.
FACTORS = (0.25, 0.5, 2 ** -0.5, 2 ** 0.5, 2.0, 4.0)
#: A move must improve the error by this share (0.5 %): smaller gains are the noise of one recording.
MIN_GAIN = 5e-3

Evaluate = Callable[[dict[str, float]], "Score | None"]   # None: the settings are refused
Report = Callable[[str], None]


@dataclass
class SearchResult:
    start: dict[str, float]
    best: dict[str, float]
    start_score: Score
    best_score: Score
    evaluations: int
    passes: int
    converged: bool
    # key -> [(value, rmse_3d or None)] along that parameter in the last pass, sorted by value
    sweeps: dict[str, list[tuple[float, float | None]]] = field(default_factory=dict)


def coordinate_search(params: tuple[Param, ...], start: dict[str, float], evaluate: Evaluate,
                      max_passes: int = 4, max_evaluations: int = 200, report: Report | None = None) -> SearchResult:
    cache: dict[tuple[float, ...], Score | None] = {}

    def score(values: dict[str, float]) -> Score | None:
        key = tuple(values[p.key] for p in params)
        if key not in cache:
            cache[key] = evaluate(values)
        return cache[key]

    point = dict(start)
    first = score(point)
    if first is None:
        raise ValueError("the starting settings are refused")
    best = first
    sweeps: dict[str, list[tuple[float, float | None]]] = {}
    passes, converged = 0, False
    while passes < max_passes and len(cache) < max_evaluations:
        passes += 1
        moved = False
        for p in params:
            here = point[p.key]
            points: list[tuple[float, float | None]] = [(here, best.objective)]
            choice, choice_score = here, best
            for v in ratio_steps(FACTORS, here, p):
                if len(cache) >= max_evaluations:
                    break
                s = score({**point, p.key: v})
                points.append((v, None if s is None else s.objective))
                if s is not None and s.objective < choice_score.objective * (1 - MIN_GAIN):
                    choice, choice_score = v, s
            sweeps[p.key] = sorted(points)
            if choice != here:
                point[p.key], best, moved = choice, choice_score, True
            if report is not None:
                report(f"pass {passes}: {p.symbol:<22} {_fmt(here)} -> {_fmt(choice)}   "
                       f"rmse 3d {best.objective * 100:.2f} cm   ({len(cache)} settings tried)")
        if not moved:
            converged = True
            break
    return SearchResult(dict(start), point, first, best, len(cache), passes, converged, sweeps)


def _fmt(v: float) -> str:
    return f"{v:.3g}"
