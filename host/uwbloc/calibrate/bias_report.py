"""What `uwbloc calibrate bias` prints and writes: per anchor the readings, the share excluded as
NLOS, the error's mean and spread before and after the model on the fit part and on the held-out
part, the model's terms; warnings where the held-out part does not confirm the fit; the same as
JSON."""
from __future__ import annotations

import math
from typing import Any

from uwbloc.range_bias import TERM_LABELS

from .bias import DEFAULT_SPLIT, AnchorFit, BiasCalibration, PartStats

# A held-out error this much larger than the fit part's (and 2 cm more) is worth a warning.
_HELD_OUT_RATIO = 1.5
_HELD_OUT_MARGIN_M = 0.02
_MANY_EXCLUDED = 0.3


def _cm(x: float, width: int = 6, sign: bool = True) -> str:
    if not math.isfinite(x):
        return "-".rjust(width)
    return f"{x * 100:{'+' if sign else ''}{width}.1f}"


def _part(p: PartStats | None) -> str:
    if p is None:
        return f"{'(none)':^27}"
    return (f"{_cm(p.before_mean_m)} {_cm(p.before_std_m, 5, False)} -> {_cm(p.after_mean_m)} "
            f"{_cm(p.after_std_m, 5, False)}")


def _share(p: PartStats | None) -> str:
    return "  -  " if p is None else f"{p.excluded_share * 100:4.1f}%"


def warnings(cal: BiasCalibration) -> list[str]:
    out = []
    for a, f in sorted(cal.anchors.items()):
        h = f.held_out
        if f.fit.excluded_share > _MANY_EXCLUDED:
            out.append(f"anchor {a}: {f.fit.excluded_share * 100:.0f}% of its readings before the split are excluded "
                       "as blocked (NLOS): check its line of sight")
        if h is None:
            continue
        if h.after_rms_m > h.before_rms_m:
            out.append(f"anchor {a}: on the held-out part the model does worse than no correction "
                       f"({h.before_rms_m * 100:.1f} -> {h.after_rms_m * 100:.1f} cm RMS): its fit part may have been "
                       "blocked (NLOS) or too short; do not trust it")
        elif h.after_rms_m > _HELD_OUT_RATIO * f.fit.after_rms_m + _HELD_OUT_MARGIN_M:
            out.append(f"anchor {a}: the held-out error ({h.after_rms_m * 100:.1f} cm RMS) is much larger than on the "
                       f"fit part ({f.fit.after_rms_m * 100:.1f} cm): the session before the split may not cover the "
                       "geometry after it")
    return out


def _model_line(f: AnchorFit) -> str:
    b = f.bias
    notes = [f"ridge {f.ridge:g}"] if len(b.terms) > 1 else []
    if any(t not in ("const_m", "range_scale") for t in b.terms):
        notes.append(f"elevations {b.elevation_deg[0]:.1f} to {b.elevation_deg[1]:.1f} deg")
    if "range_scale" in b.terms:
        notes.append(f"distances {b.distance_m[0]:.2f} to {b.distance_m[1]:.2f} m")
    if f.unsupported:
        notes.append("the path cannot tell: " + ", ".join(TERM_LABELS[t] for t in f.unsupported))
    return f"{f.anchor_id:6d}  {b.describe()}" + (f"  ({'; '.join(notes)})" if notes else "")


def split_line(cal: BiasCalibration) -> str:
    s = cal.session
    after = cal.split_s - s.start_s
    why = f"{DEFAULT_SPLIT:.0%} of the session, the default" if cal.split_default else "--until-s"
    held = f"held out {cal.split_s:.2f}-{s.end_s:.2f} s" if cal.held_part is not None else \
        "nothing held out (the split is after the session)"
    return (f"fit on {s.start_s:.2f}-{min(cal.split_s, s.end_s):.2f} s (T = {after:.2f} s after the session start: "
            f"{why}), {held}")


def summary(cal: BiasCalibration, title: str) -> str:
    s = cal.session
    lines = [(f"{title}: {s.rangings} rangings ({s.failed} failed, {s.no_truth} without truth), "
              f"{s.t_s.size} paired with truth over {s.start_s:.2f}-{s.end_s:.2f} s"),
             split_line(cal),
             (f"error = measured - true range (cm); readings beyond {cal.options.reject_k:g} robust std of the model "
              "are excluded (NLOS) from the means and stds"),
             ("anchor  readings fit/held  excluded fit/held   fit part: mean   std -> mean   std   "
              "held out: mean   std -> mean   std")]
    for a, f in sorted(cal.anchors.items()):
        n_held = f.held_out.readings if f.held_out is not None else 0
        lines.append(f"{a:6d}  {f.fit.readings:>8d}/{n_held:<8d} {_share(f.fit)}/{_share(f.held_out)}      "
                     f"{_part(f.fit)}      {_part(f.held_out)}")
    n_held = cal.held_part.readings if cal.held_part is not None else 0
    lines.append(f"{'all':>6}  {cal.fit_part.readings:>8d}/{n_held:<8d} "
                 f"{_share(cal.fit_part)}/{_share(cal.held_part)}      "
                 f"{_part(cal.fit_part)}      {_part(cal.held_part)}")
    lines.append("model per anchor (bias = measured - true; el, az: the tag seen from the anchor; "
                 "terms chosen by cross-validation over time blocks):")
    lines.extend(_model_line(f) for _, f in sorted(cal.anchors.items()))
    lines.extend(f"warning: {w}" for w in warnings(cal))
    return "\n".join(lines)


def _stats(p: PartStats | None) -> dict[str, Any] | None:
    if p is None:
        return None
    return {"readings": p.readings, "excluded": p.excluded, "excluded_share": round(p.excluded_share, 5),
            "before": {"mean_m": round(p.before_mean_m, 5), "std_m": round(p.before_std_m, 5),
                       "rms_m": round(p.before_rms_m, 5)},
            "after": {"mean_m": round(p.after_mean_m, 5), "std_m": round(p.after_std_m, 5),
                      "rms_m": round(p.after_rms_m, 5)}}


def to_json(cal: BiasCalibration) -> dict[str, Any]:
    s = cal.session
    return {
        "session": {"rangings": s.rangings, "failed": s.failed, "without_truth": s.no_truth, "paired": int(s.t_s.size),
                    "start_s": round(s.start_s, 4), "end_s": round(s.end_s, 4),
                    "split_s": round(cal.split_s, 4), "split_after_start_s": round(cal.split_s - s.start_s, 4),
                    "split_default": cal.split_default, "reject_k": cal.options.reject_k},
        "anchors": {str(a): {"model": f.bias.to_mapping(), "terms": list(f.bias.terms), "ridge": f.ridge,
                             "scale_m": round(f.scale_m, 5), "not_estimable": list(f.unsupported),
                             "fit": _stats(f.fit), "held_out": _stats(f.held_out),
                             "cv": [{"terms": list(c.terms), "ridge": c.ridge, "score": round(c.score, 5),
                                     "folds": c.folds} for c in f.cv]}
                    for a, f in sorted(cal.anchors.items())},
        "all": {"fit": _stats(cal.fit_part), "held_out": _stats(cal.held_part)},
        "warnings": warnings(cal),
    }
