"""The whole self-localization chain on a set of readings: pair statistics, reference frame,
first estimates, refinement with antenna-delay offsets, mirror and offsets."""
from __future__ import annotations

import itertools
import math
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from uwbloc.anchors import MIN_ANCHORS, AnchorSet

from .delays import DelayFit, DelayMode, fit_delays
from .errors import CalibrationError
from .frame import should_mirror, shifted
from .geometry import choose_signs, reference_frame, trilaterate
from .pairs import Pair, PairFilter, PairStats, Reading, pair_stats, weight_sigma
from .refine import refine

# What the range model d_ij = |p_i - p_j| (+ offsets) leaves out of one pair's mean: the two
# antennas' patterns where each sees the other (+-15 cm with orientation, crazyflie-firmware
# issue 680) and what is left of the nodes' own delays. The anchors' position std for the host
# (`position_std_m`) is the refinement's covariance with this on every pair: the pairs' own
# scatter (millimetres) says nothing of it, and a fit with 2-3 redundant pairs cannot measure it.
# At 0.15 m the realistic room's position errors over these stds (mean square per coordinate)
# are 1.4 on seeds 1-5 (where it was chosen) and 0.6 on seeds 6-10 (docs/calibration.md).
MODEL_ERROR_M = 0.15

# A pair whose residual exceeds both of these is named in a warning.
_SUSPECT_SIGMAS = 4.0
_SUSPECT_M = 0.05


@dataclass(frozen=True)
class CalibrationOptions:
    references: tuple[int, int, int] | None = None  # None: the three lowest ids that form a triangle
    pair_filter: PairFilter = PairFilter()
    delays: DelayMode = "auto"
    mirror: bool = False                # mirror the result through the xy-plane
    above: tuple[int, ...] = ()         # or: anchors known to be above the reference plane
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class AnchorResult:
    anchor_id: int
    position: np.ndarray        # final: reference frame, mirrored if so, plus the offset
    frame_position: np.ndarray  # reference frame (mirrored if so), no offset
    initial: np.ndarray         # first estimate (closed form or three-variable solver), same frame
    shift_m: float              # how far the refinement moved it
    std_m: np.ndarray           # per coordinate, from the refinement's covariance
    pairs: int
    residual_rms_m: float
    offset_m: float             # its antenna-delay offset (applied, or estimated only: see delays)
    offset_std_m: float


@dataclass(frozen=True)
class Calibration:
    anchors: AnchorSet
    results: dict[int, AnchorResult]
    pairs: dict[Pair, PairStats]
    residuals_m: dict[Pair, float]
    references: tuple[int, int, int]
    mirrored: bool
    mirror_note: str
    delays: DelayFit
    not_located: dict[int, str]
    warnings: list[str] = field(default_factory=list)
    position_std_m: dict[int, tuple[float, float, float]] = field(default_factory=dict)
    """Each anchor's position std per coordinate with the range model's own error
    (MODEL_ERROR_M on every pair; 0 where the frame fixes a coordinate), for the host setting
    anchor_position_std_m."""

    @property
    def offsets_applied(self) -> dict[int, float]:
        """Offsets for the pipeline's anchor_offsets_m (empty unless the fit applied a model)."""
        if self.delays.applied == "none":
            return {}
        return {a: r.offset_m for a, r in self.results.items()}


def _choose_references(stats: dict[Pair, PairStats], present: list[int],
                       wanted: tuple[int, int, int] | None) -> tuple[tuple[int, int, int], np.ndarray]:
    def frame(t: tuple[int, int, int]) -> np.ndarray:
        r1, r2, r3 = t
        for p in ((r1, r2), (r1, r3), (r2, r3)):
            if tuple(sorted(p)) not in stats:
                raise CalibrationError(f"reference anchors {r1}, {r2}, {r3}: no distance between anchors "
                                       f"{p[0]} and {p[1]}")
        d = lambda a, b: stats[(min(a, b), max(a, b))].mean_m  # noqa: E731
        return reference_frame(t, d(r1, r2), d(r1, r3), d(r2, r3))

    if wanted is not None:
        return wanted, frame(wanted)
    first_error: CalibrationError | None = None
    for trio in itertools.combinations(sorted(present), 3):
        try:
            return trio, frame(trio)
        except CalibrationError as e:
            first_error = first_error or e
    raise first_error or CalibrationError(f"only {len(present)} anchors have distances: 3 are needed for the frame")


def calibrate(readings: Iterable[Reading], asked: Iterable[int], options: CalibrationOptions = CalibrationOptions()
              ) -> Calibration:
    asked_ids = sorted(set(asked))
    stats = pair_stats(readings, options.pair_filter)
    present = sorted({a for p in stats for a in p})
    not_located = {a: "no distance measured (switched off, or out of range)" for a in asked_ids if a not in present}
    warnings: list[str] = []
    if options.references is not None:
        for r in options.references:
            if r not in present:
                raise CalibrationError(f"reference anchor {r}: {not_located.get(r, 'no distance measured')}")
    refs, ref_pos = _choose_references(stats, present, options.references)
    if options.references is None and refs != tuple(asked_ids[:3]):
        warnings.append(f"the reference frame is built on anchors {refs[0]}, {refs[1]}, {refs[2]} "
                        f"(anchors {', '.join(str(a) for a in asked_ids[:3] if a not in refs)} could not serve)")
    d = {p: s.mean_m for p, s in stats.items()}

    initial = {r: ref_pos[k] for k, r in enumerate(refs)}
    for a in present:
        if a in refs:
            continue
        missing = [r for r in refs if (min(a, r), max(a, r)) not in d]
        if missing:
            not_located[a] = f"no distance to reference anchor {missing[0]}"
            continue
        tri = trilaterate(ref_pos, np.array([d[(min(a, r), max(a, r))] for r in refs]))
        if not tri.converged:
            not_located[a] = "the three-variable solver did not converge"
            continue
        initial[a] = tri.position
    initial = choose_signs(initial, d, refs)
    located = sorted(initial)
    if len(located) < MIN_ANCHORS:
        warnings.append(f"only {len(located)} anchors located: a flight needs {MIN_ANCHORS}")

    used = {p: (s.mean_m, weight_sigma(s)) for p, s in stats.items() if p[0] in initial and p[1] in initial}
    fit = fit_delays(initial, used, refs, options.delays)
    ref = fit.refinement
    shown = fit.refinement if fit.applied != "none" or fit.estimate is None else fit.estimate

    flip, note = (True, "mirrored through the xy-plane (--mirror)") if options.mirror else \
        should_mirror(ref.positions, options.above)
    sign = np.array([1.0, 1.0, -1.0 if flip else 1.0])
    frame_pos = {a: ref.positions[a] * sign for a in located}
    anchors = shifted(AnchorSet(tuple(located), np.array([frame_pos[a] for a in located])), options.offset)

    results = {}
    for a in located:
        own = [r for p, r in ref.residuals_m.items() if a in p]
        results[a] = AnchorResult(
            a, anchors.position(a).copy(), frame_pos[a], initial[a] * sign,
            float(np.linalg.norm(ref.positions[a] - initial[a])), ref.position_std_m[a], len(own),
            math.sqrt(sum(r * r for r in own) / len(own)) if own else 0.0,
            shown.offsets_m.get(a, 0.0), shown.offset_std_m.get(a, 0.0))
    for pair, res in sorted(ref.residuals_m.items(), key=lambda kv: -abs(kv[1])):
        if abs(res) > max(_SUSPECT_SIGMAS * used[pair][1], _SUSPECT_M):
            warnings.append(f"pair {pair[0]}-{pair[1]}: the solution disagrees with its distance by {res * 100:+.1f} "
                            f"cm "
                            "(a blocked or reflected path?)")
    with_model = {p: (m, math.hypot(sg, MODEL_ERROR_M)) for p, (m, sg) in used.items()}
    honest = refine({a: v.copy() for a, v in ref.positions.items()}, with_model, refs, ref.model)
    stds = {a: (float(s[0]), float(s[1]), float(s[2])) for a, s in honest.position_std_m.items()}
    return Calibration(anchors, results, stats, ref.residuals_m, refs, flip, note, fit, not_located, warnings, stds)
