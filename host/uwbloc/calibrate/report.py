"""What a calibration prints and writes: the table of anchors (position, residual, how far the
refinement moved it, antenna-delay offset), the pairs' spread, and the same as JSON."""
from __future__ import annotations

from typing import Any

import numpy as np

from .delays import combined_delay_ticks
from .link import LocalizeRun
from .solve import Calibration


def anchor_table(cal: Calibration) -> str:
    applied = cal.delays.applied != "none"
    head = "offset cm" if applied else "offset cm*"
    lines = [f"anchor      x m      y m      z m  pairs  resid cm  moved cm  {head}"]
    for a, r in sorted(cal.results.items()):
        off = f"{r.offset_m * 100:+6.1f} +-{r.offset_std_m * 100:.1f}" if cal.delays.estimate is not None else "     -"
        lines.append(f"{a:6d} {r.position[0]:8.3f} {r.position[1]:8.3f} {r.position[2]:8.3f} {r.pairs:6d} "
                     f"{r.residual_rms_m * 100:9.1f} {r.shift_m * 100:9.1f}  {off}")
    for a, why in sorted(cal.not_located.items()):
        lines.append(f"{a:6d}  not located: {why}")
    return "\n".join(lines)


def pair_table(cal: Calibration) -> str:
    lines = ["pair   distance m  spread cm  used/got  residual cm"]
    for p, s in sorted(cal.pairs.items()):
        res = cal.residuals_m.get(p)
        rtext = f"{res * 100:+10.1f}" if res is not None else "      (unused)"
        lines.append(f"{p[0]:2d}-{p[1]:<2d} {s.mean_m:11.3f} {s.std_m * 100:10.1f} {s.used:5d}/{s.received:<4d}{rtext}")
    return "\n".join(lines)


def pair_bias(cal: Calibration) -> dict[int, tuple[float, float]]:
    """Each anchor's constant range bias from the pairs, with its standard error: its antenna-delay
    offset (applied or estimated only); empty when the pairs cannot estimate one."""
    if cal.delays.estimate is None:
        return {}
    return {a: (r.offset_m, r.offset_std_m) for a, r in sorted(cal.results.items())}


def pair_bias_lines(cal: Calibration, written_to: str | None) -> list[str]:
    """What the pairs say about each anchor's range bias, and what writing it would change."""
    bias = pair_bias(cal)
    if not bias:  # the delays' note above says why
        return []
    shares = ", ".join(f"{a}: {b * 100:+.1f} +-{s * 100:.1f}" for a, (b, s) in bias.items())
    lines = [f"range bias from the pairs ({cal.delays.estimate.model if cal.delays.estimate else ''}, cm +- standard "
             f"error; each anchor's share only, the tag's own share adds to every anchor): {shares}"]
    if cal.delays.applied == "none":
        lines.append("  they are not significant: " + cal.delays.note)
    if written_to is None:
        lines.append("  not written: --write-bias puts them into the anchors file as each anchor's range_bias "
                     "const_m, and sim, replay and run then subtract them from every reading of that anchor")
    else:
        lines.append(f"  written into {written_to} as each anchor's range_bias const_m: sim, replay and run "
                     "subtract them from every reading of that anchor")
    return lines


def summary(cal: Calibration, run: LocalizeRun | None, sim_time_s: float | None = None) -> str:
    out = []
    if run is not None:
        when = (f"{sim_time_s:.2f} s simulated ({run.wall_s:.1f} s wall)" if sim_time_s is not None
                else f"{run.wall_s:.1f} s")
        got = len(run.readings)
        out.append(f"uwbloc calibrate: {len(run.request.anchor_ids)} anchors asked, {got} of {run.expected} readings "
                   f"in {when}")
        if run.missing:
            out.append(f"  anchors that did not take part: {', '.join(str(a) for a in run.missing)}")
        if run.final_lost:
            out.append("  the base station's final report was lost on the line: who took part is inferred from the "
                       "readings")
        if run.gave_up:
            out.append("  the base station gave the sequence up (the token was lost): solved with what arrived")
        s = run.frames
        if s.dropped:
            out.append(f"  serial: {s.frames} frames, {s.dropped} dropped (garbage {s.garbage}, CRC {s.crc}, "
                       f"truncated {s.truncated}, oversized {s.oversized}, unknown type {s.unknown_type})")
    r1, r2, r3 = cal.references
    out.append(f"frame: anchor {r1} at the origin, anchor {r3} on +x, anchor {r2} in the xy-plane (y > 0); "
               f"z: {cal.mirror_note}")
    out.append(cal.delays.note)
    out.append(anchor_table(cal))
    if cal.delays.applied == "none" and cal.delays.estimate is not None:
        out.append("  * estimated, not applied")
    out.append(pair_table(cal))
    out.extend(f"warning: {w}" for w in cal.warnings)
    return "\n".join(out)


def _vec(v: np.ndarray) -> list[float]:
    return [round(float(x), 5) for x in v]


def to_json(cal: Calibration, run: LocalizeRun | None = None, extra: dict[str, Any] | None = None) -> dict[str, Any]:
    d: dict[str, Any] = {
        "references": list(cal.references),
        "mirrored": cal.mirrored,
        "mirror_note": cal.mirror_note,
        "delays": {"applied": cal.delays.applied, "note": cal.delays.note,
                   "estimated": cal.delays.estimate.model if cal.delays.estimate is not None else None},
        "anchors": {str(a): {"position_m": _vec(r.position), "frame_position_m": _vec(r.frame_position),
                             "initial_m": _vec(r.initial), "refinement_shift_m": round(r.shift_m, 5),
                             "std_m": _vec(r.std_m), "pairs": r.pairs, "residual_rms_m": round(r.residual_rms_m, 5),
                             "offset_m": round(r.offset_m, 5), "offset_std_m": round(r.offset_std_m, 5),
                             "offset_delay_ticks": round(combined_delay_ticks(r.offset_m), 1)}
                    for a, r in sorted(cal.results.items())},
        "not_located": {str(a): why for a, why in sorted(cal.not_located.items())},
        "pairs": {f"{p[0]}-{p[1]}": {"distance_m": round(s.mean_m, 5), "spread_m": round(s.std_m, 5),
                                     "sem_m": round(s.sem_m, 5), "used": s.used, "received": s.received,
                                     "forward_m": s.forward_m, "backward_m": s.backward_m,
                                     "residual_m": round(cal.residuals_m[p], 5) if p in cal.residuals_m else None}
                  for p, s in sorted(cal.pairs.items())},
        "warnings": list(cal.warnings),
    }
    if run is not None:
        s = run.frames
        d["run"] = {"session": run.request.session, "anchors_asked": list(run.request.anchor_ids),
                    "rangings_per_pair": run.request.rangings, "pair_timeout_ms": run.request.pair_timeout_ms,
                    "readings": len(run.readings), "expected": run.expected, "missing": list(run.missing),
                    "gave_up": run.gave_up, "final_lost": run.final_lost, "wall_s": round(run.wall_s, 3),
                    "serial": {"frames": s.frames, "garbage": s.garbage, "crc": s.crc, "truncated": s.truncated,
                               "oversized": s.oversized, "unknown_type": s.unknown_type, "invalid": s.invalid}}
    if extra:
        d.update(extra)
    return d
