"""Antenna-delay offsets from the redundant pairs (beyond the seed).

An anchor whose antenna delays are off by dTX + dRX reads every range long by
b = (dTX + dRX) / 2 (in metres of flight), so a pair reads |p_i - p_j| + b_i + b_j. With N
anchors there are N(N-1)/2 pairs and 3N - 6 unknown coordinates; offsets add one unknown
("common": every anchor off by the same b) or N ("per-anchor"). They are estimable only when the
pairs outnumber the unknowns and the weighted Jacobian has full rank: per-anchor offsets need
8 anchors or more, a common one 5 (6 for any redundancy). "auto" fits the richest estimable
model and keeps it only if it explains the distances significantly better than no offsets
(likelihood-ratio test at 99 %); otherwise it reports the estimate and applies nothing.

The pipeline uses them through the host setting `anchor_offsets_m` (subtracted from every range
of that anchor): `write_host_config` writes a settings file for `--config` of sim/replay/run."""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from uwbloc.fileio import write_text_atomic
from uwbloc.protocol import SPEED_OF_LIGHT_MPS, TICK_HZ

from .errors import CalibrationError
from .refine import OffsetModel, Refinement, refine

DelayMode = Literal["auto", "per-anchor", "common", "off"]
DELAY_MODES: tuple[str, ...] = ("auto", "per-anchor", "common", "off")
M_PER_TICK = SPEED_OF_LIGHT_MPS / TICK_HZ
# Offsets known worse than this are not worth applying (a DW1000's delay error is ~10-40 cm).
MAX_OFFSET_STD_M = 0.05
_MIN_SINGULAR_RATIO = 1e-6


@dataclass(frozen=True)
class DelayFit:
    refinement: Refinement       # the one whose positions are used
    applied: OffsetModel          # offsets in refinement.offsets_m are applied unless "none"
    estimate: Refinement | None  # the richest estimable offset model, applied or not
    note: str                     # why, in one line


def unknowns(n_anchors: int, model: OffsetModel) -> int:
    return 3 * n_anchors - 6 + {"none": 0, "common": 1, "per-anchor": n_anchors}[model]


def _chi2_quantile_99(k: int) -> float:
    """Wilson-Hilferty approximation of the 99 % quantile of chi-squared with k degrees of freedom."""
    z = 2.3263
    h = 2.0 / (9.0 * k)
    return k * (1.0 - h + z * math.sqrt(h)) ** 3


def _estimable(ref: Refinement) -> tuple[bool, str]:
    if ref.singular_ratio < _MIN_SINGULAR_RATIO:
        return False, "the geometry does not separate them from the positions"
    worst = max(ref.offset_std_m.values())
    if not math.isfinite(worst) or worst > MAX_OFFSET_STD_M:
        return False, f"they would be known to +-{worst * 100:.0f} cm only"
    return True, ""


def fit_delays(initial: dict[int, np.ndarray], pairs: dict[tuple[int, int], tuple[float, float]],
               refs: tuple[int, int, int], mode: DelayMode = "auto") -> DelayFit:
    n, p = len(initial), len(pairs)
    plain = refine(initial, pairs, refs, "none")
    if mode == "off":
        return DelayFit(plain, "none", None, "antenna-delay offsets not estimated (--delays off)")
    wanted: tuple[OffsetModel, ...] = ("per-anchor", "common") if mode == "auto" else (mode,)
    reasons: list[str] = []
    estimate: Refinement | None = None
    for model in wanted:
        need = unknowns(n, model)
        if p < need:
            reasons.append(f"{model}: {n} anchors give {p} pairs for {need} unknowns")
            continue
        ref = refine({a: v.copy() for a, v in plain.positions.items()}, pairs, refs, model)
        ok, why = _estimable(ref)
        if not ok:
            reasons.append(f"{model}: {why}")
            continue
        if mode != "auto":
            return DelayFit(ref, model, ref, f"{model} antenna-delay offsets estimated (--delays {mode})")
        drop = plain.chi2 - ref.chi2
        limit = _chi2_quantile_99(need - unknowns(n, "none"))
        if drop > limit:
            return DelayFit(ref, model, ref, f"{model} antenna-delay offsets applied: they explain the "
                                             f"distances better (chi2 down {drop:.1f}, significant above {limit:.1f})")
        reasons.append(f"{model}: not significant (chi2 down {drop:.1f} < {limit:.1f})")
        estimate = estimate or ref
    if mode != "auto":
        raise CalibrationError(f"--delays {mode}: the offsets cannot be estimated ({'; '.join(reasons)})")
    verb = "estimated but not applied" if estimate is not None else "not estimable"
    return DelayFit(plain, "none", estimate, f"antenna-delay offsets {verb} (" + "; ".join(reasons) + ")")


def combined_delay_ticks(offset_m: float) -> float:
    """The TX + RX antenna-delay error an offset stands for, in DW1000 ticks."""
    return 2.0 * offset_m / M_PER_TICK


def write_host_config(path: str | Path, offsets_m: dict[int, float], note: str,
                      position_std_m: dict[int, tuple[float, float, float]] | None = None) -> None:
    """A host settings file (`--config` of sim/replay/run) carrying the offsets (and, given,
    the anchors' position std, for the poses' covariance)."""
    body = ", ".join(f"{a}: {offsets_m[a]:.4f}" for a in sorted(offsets_m))
    text = ("# Written by `uwbloc calibrate`: per-anchor range offsets (antenna-delay errors) in metres,\n"
            "# subtracted from every range of that anchor. Use with --config of sim, replay or run.\n"
            f"# {note}\n"
            f"host:\n  anchor_offsets_m: {{{body}}}\n")
    if position_std_m:
        stds = ", ".join(f"{a}: [{', '.join(f'{c:.4f}' for c in position_std_m[a])}]" for a in sorted(position_std_m))
        text += ("  # how well the self-localization placed each anchor (x, y, z std, m): in every pose's covariance\n"
                 f"  anchor_position_std_m: {{{stds}}}\n")
    write_text_atomic(path, text)
