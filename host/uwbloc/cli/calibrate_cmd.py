"""`uwbloc calibrate`: anchor self-localization through the base station (seed 4.2, 4.3)."""
from __future__ import annotations

import argparse
import dataclasses
import random
import sys
from typing import Any

import numpy as np

from uwbloc.anchors import AnchorSet, anchor_id_problem, save_anchors
from uwbloc.calibrate import plausible
from uwbloc.calibrate.delays import DELAY_MODES, write_host_config
from uwbloc.calibrate.errors import CalibrationError
from uwbloc.calibrate.frame import to_frame
from uwbloc.calibrate.link import BaseStationLink, LocalizeRequest, LocalizeRun, ids_of
from uwbloc.calibrate.pairs import PairFilter
from uwbloc.calibrate.report import pair_bias, pair_bias_lines, summary, to_json
from uwbloc.calibrate.solve import Calibration, CalibrationOptions, calibrate
from uwbloc.fileio import check_paths, write_json
from uwbloc.limits import MAX_BAUD, MAX_RUN_S, MIN_BAUD
from uwbloc.protocol import ID_MAX, MAX_ANCHORS
from uwbloc.range_bias import AnchorBias, RangeBiasModel

from . import bias_cmd
from .bounds import count, seconds
from .errors import UserError
from .progress import Progress

DEFAULT_IDS = (0, 1, 2, 3, 4, 5)  # the seed's system: six anchors, numbered from 0 as the Crazyflie does


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "calibrate", help="self-localize the anchors (base station or --sim), write the anchors file",
        usage="uwbloc calibrate (--port DEV | --sim [--scenario FILE]) [options] | uwbloc calibrate bias ...",
        # short: errors stay 2 lines
        description="Start the anchors' self-localization through the base station (seed 4.3.2): each anchor in "
                    "turn ranges every other one; the host averages and filters the distances, builds the "
                    "reference frame on the three lowest ids i < j < k (i at the origin, k on +x, j in the xy-plane "
                    "with y > 0), "
                    "places the others, refines the whole problem, estimates antenna-delay offsets when the pairs "
                    "allow, and prints a table of positions and residuals. --sim runs the same serial protocol "
                    "against the simulated room through a pseudo-terminal. `uwbloc calibrate bias` fits the "
                    "anchors' range bias against motion-capture truth instead.")
    src = p.add_mutually_exclusive_group()  # one of them, unless `bias` (checked in run)
    src.add_argument("--port", metavar="DEV", help="the base station's serial port, e.g. /dev/ttyACM0")
    src.add_argument("--sim", action="store_true", help="calibrate the simulated room of --scenario")
    p.add_argument("--scenario", metavar="FILE",
                   help="with --sim: scenario YAML (true anchors, radio); default: embedded")
    p.add_argument("--seed", type=int, metavar="N", help="with --sim: random seed (overrides the scenario)")
    p.add_argument("--serial-faults", type=float, metavar="P", default=0.0,
                   help="with --sim: corrupt each base-station frame with probability P per fault "
                        "(inserted garbage, a flipped bit, a cut frame)")
    p.add_argument("--ids", metavar="IDS", help="anchors taking part (0-255), e.g. 0-5 or 1,2,3,5 "
                                                "(default 0-5; with --sim the scenario's)")
    p.add_argument("--rangings", type=int, default=20, metavar="N", help="rangings per anchor and direction (1-255)")
    p.add_argument("--pair-timeout-ms", type=int, default=50, metavar="MS",
                   help="give up on a pair after this long without a good ranging (1-65535)")
    p.add_argument("--baud", type=count(MIN_BAUD, MAX_BAUD), default=115200, help="serial baud rate")
    p.add_argument("--timeout", type=seconds(MAX_RUN_S), metavar="S",
                   help="give up when the sequence has not ended after S seconds (default: twice the longest "
                        "the anchors and rangings asked for can take, plus 10 s)")
    p.add_argument("--reference", metavar="I,J,K",
                   help="reference anchors (default: the three lowest ids, or the lowest that answer)")
    p.add_argument("--reject", type=float, default=4.0, metavar="K",
                   help="drop readings more than K robust standard deviations from their pair's median")
    p.add_argument("--delays", choices=DELAY_MODES, default="auto",
                   help="antenna-delay offsets: auto (when estimable and significant), per-anchor, common, off")
    zsign = p.add_mutually_exclusive_group()
    zsign.add_argument("--mirror", action="store_true", help="mirror the result through the xy-plane (z -> -z)")
    zsign.add_argument("--above", metavar="IDS", help="anchors above the reference plane: mirror so that they are")
    p.add_argument("--offset", nargs=3, type=float, metavar=("DX", "DY", "DZ"), default=(0.0, 0.0, 0.0),
                   help="add to every position (e.g. 0 0 0.2 when the reference anchors stand 20 cm high)")
    p.add_argument("--out", metavar="FILE", help="write the anchors file (cfclient's YAML format)")
    p.add_argument("--host-config", metavar="FILE",
                   help="write a host settings file with the antenna-delay offsets and the anchors' position std "
                        "(for --config of sim, replay, run)")
    p.add_argument("--write-bias", action="store_true",
                   help="with --out: write each anchor's antenna-delay offset, estimated from the pairs, into the "
                        "anchors file as its constant range bias (range_bias const_m); without it they are only shown")
    p.add_argument("--json", metavar="FILE", help="write the results as JSON ('-' for stdout)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=run)
    bias_cmd.add_parser(p.add_subparsers(dest="calibrate_verb", metavar="bias", parser_class=type(p)))


def parse_ids(text: str, what: str) -> tuple[int, ...]:
    """'0-5', '1,2,3,5', '1-3,7' -> sorted anchor ids (0-255, at most MAX_ANCHORS)."""
    out: set[int] = set()
    try:
        for part in text.split(","):
            part = part.strip()
            if "-" in part:
                lo, hi = (int(x) for x in part.split("-", 1))
                out.update(range(lo, hi + 1))
            elif part:
                out.add(int(part))
    except ValueError:
        raise UserError(f"{what}: {text!r} is not a list of anchor ids (e.g. 0-5 or 1,2,3,5)") from None
    bad = [i for i in out if anchor_id_problem(i) is not None]
    if bad or not out:
        raise UserError(f"{what}: anchor ids are 0-{ID_MAX}, got {text!r}")
    if len(out) > MAX_ANCHORS:
        raise UserError(f"{what}: {len(out)} anchors, one run handles at most {MAX_ANCHORS}")
    return tuple(sorted(out))


def _options(args: argparse.Namespace) -> CalibrationOptions:
    refs = None
    if args.reference:
        parts = [x for x in args.reference.split(",") if x.strip()]
        try:
            refs = tuple(int(x) for x in parts)
        except ValueError:
            refs = ()
        if len(refs) != 3 or len(set(refs)) != 3 or any(anchor_id_problem(r) is not None for r in refs):
            raise UserError(f"--reference: three different anchor ids, e.g. 0,1,2 (got {args.reference!r})")
    if not args.reject > 1:
        raise UserError(f"--reject must be > 1, not {args.reject}")
    if not all(np.isfinite(args.offset)):
        raise UserError(f"--offset: DX DY DZ must be finite numbers, got {' '.join(str(v) for v in args.offset)}")
    above = parse_ids(args.above, "--above") if args.above else ()
    dx, dy, dz = (float(v) for v in args.offset)
    return CalibrationOptions(references=refs, pair_filter=PairFilter(reject_k=args.reject),  # type: ignore[arg-type]
                              delays=args.delays, mirror=args.mirror, above=above, offset=(dx, dy, dz))


def _check_args(args: argparse.Namespace) -> None:
    if not args.port and not args.sim:
        raise UserError("one of the arguments --port --sim is required (or `uwbloc calibrate bias`)")
    if not 1 <= args.rangings <= 255:
        raise UserError(f"--rangings must be in 1-255, not {args.rangings}")
    if not 1 <= args.pair_timeout_ms <= 65535:
        raise UserError(f"--pair-timeout-ms must be in 1-65535, not {args.pair_timeout_ms}")
    if not args.sim and (args.scenario or args.seed is not None or args.serial_faults):
        raise UserError("--scenario, --seed and --serial-faults go with --sim")
    if not 0 <= args.serial_faults < 1:
        raise UserError(f"--serial-faults must be in [0, 1), not {args.serial_faults}")
    if args.write_bias and not args.out:
        raise UserError("--write-bias writes into the anchors file: give --out FILE")
    if args.write_bias and args.host_config:
        raise UserError("--write-bias and --host-config would each subtract the same offsets: choose one")


class _Progress:
    """Progress of the ranging phase on stderr: a line per finished turn, and a running count."""

    def __init__(self, request: LocalizeRequest, enabled: bool) -> None:
        self.enabled = enabled
        self.bar = Progress("ranging", request.rangings * len(request.anchor_ids) * (len(request.anchor_ids) - 1),
                            unit="readings", enabled=enabled)
        self.turns_seen = 0

    def __call__(self, run: LocalizeRun) -> None:
        if not self.enabled:
            return
        ids = run.request.anchor_ids
        for anchor, done in list(run.turns.items())[self.turns_seen:]:
            ranged = ", ".join(str(a) for a in ids_of(done.answered_mask, ids)) or "none"
            silent = ", ".join(str(a) for a in ids_of(done.missing_mask, ids))
            self.bar.done()
            print(f"anchor {anchor}: ranged {ranged}" + (f"; no answer from {silent}" if silent else ""),
                  file=sys.stderr)
        self.turns_seen = len(run.turns)
        current = run.readings[-1].initiator if run.readings else None
        self.bar.update(len(run.readings), f"anchor {current} ranging" if current else "")

    def close(self) -> None:
        self.bar.done()


#: Sequences tried when one brings no reading at all (what a user would do: run it again).
LOCALIZE_ATTEMPTS = 3


def _localize(link: BaseStationLink, req: LocalizeRequest, quiet: bool) -> LocalizeRun:
    for attempt in range(1, LOCALIZE_ATTEMPTS + 1):
        link.check_ready()
        progress = _Progress(req, not quiet)
        try:
            run = link.localize(req, progress)
        finally:
            progress.close()
        if run.readings or attempt == LOCALIZE_ATTEMPTS:
            return run
        if not quiet:
            print(f"no anchor ranged any other (the base station: {_no_readings(run)}); starting again "
                  f"({attempt + 1} of {LOCALIZE_ATTEMPTS})", file=sys.stderr)
        req = dataclasses.replace(req, session=req.session % 255 + 1)  # late frames of this one are ignored
    raise AssertionError("unreachable")


def _no_readings(run: LocalizeRun) -> str:
    if run.final is None:
        return "no final report"
    answered = ids_of(run.final.answered_mask, run.request.anchor_ids)
    who = "anchors " + ", ".join(map(str, answered)) if answered else "nobody"
    return f"{who} answered after {run.wall_s * 1e3:.0f} ms"


def _truth(cal: Calibration, true: AnchorSet, true_offsets: dict[int, float]) -> dict[str, Any]:
    """The calibration against the simulated room, in the reference frame the true positions of
    the reference anchors define (the only frame distances can give)."""
    r1, r2, r3 = (true.position(r) for r in cal.references)
    frame = to_frame(true.positions, r1, r2, r3)
    errors = {a: float(np.linalg.norm(res.frame_position - frame[true.index(a)]))
              for a, res in cal.results.items() if a in true}
    rms = float(np.sqrt(np.mean(np.square(list(errors.values()))))) if errors else float("nan")
    out: dict[str, Any] = {"rms_m": rms, "error_m": {str(a): round(e, 5) for a, e in sorted(errors.items())}}
    # The mirror image fits when the reference triangle turns clockwise seen from above.
    flipped = [float(np.linalg.norm(res.frame_position * (1, 1, -1) - frame[true.index(a)]))
               for a, res in cal.results.items() if a in true]
    out["mirror_rms_m"] = float(np.sqrt(np.mean(np.square(flipped)))) if flipped else float("nan")
    out["offsets_true_m"] = {str(a): round(v, 5) for a, v in sorted(true_offsets.items())}
    if cal.delays.estimate is not None:
        est = {a: r.offset_m for a, r in cal.results.items() if a in true_offsets}
        diff = [est[a] - true_offsets[a] for a in est]
        out["offsets_error_rms_m"] = float(np.sqrt(np.mean(np.square(diff)))) if diff else None
    return out


def _truth_lines(t: dict[str, Any]) -> str:
    worst = max(t["error_m"].items(), key=lambda kv: kv[1]) if t["error_m"] else ("-", 0.0)
    line = (f"against the simulated room (reference frame): RMS {t['rms_m'] * 100:.1f} cm, "
            f"worst anchor {worst[0]} {worst[1] * 100:.1f} cm")
    if t["mirror_rms_m"] < t["rms_m"] / 2:
        line += (f" (its mirror image: {t['mirror_rms_m'] * 100:.1f} cm; the reference anchors turn clockwise "
                 "seen from above: --mirror)")
    if t.get("offsets_error_rms_m") is not None:
        line += f"; antenna-delay offsets off by {t['offsets_error_rms_m'] * 100:.1f} cm RMS"
    return line


def run(args: argparse.Namespace) -> int:
    _check_args(args)
    check_paths({"--scenario": args.scenario, "--port": None},
                {"--out": args.out, "--host-config": args.host_config, "--json": args.json})
    options = _options(args)
    if args.sim:
        from uwbloc.scenario import load_scenario
        from uwbloc.sim.serial_link import SerialFaults
        from uwbloc.sim_setup import calibrate_room

        sc = load_scenario(args.scenario)
        arena_cfg = sc.arena if args.seed is None else dataclasses.replace(sc.arena, seed=args.seed)
        ids = parse_ids(args.ids, "--ids") if args.ids else sc.anchors.ids
        p = args.serial_faults
        room = calibrate_room(arena_cfg, ids, options, args.rangings, args.pair_timeout_ms,
                              SerialFaults(p, p, p, seed=arena_cfg.seed), args.baud, timeout=args.timeout,
                              localize=lambda link, req: _localize(link, req, args.quiet))
        cal, result, sim_time, true_offsets = room.calibration, room.run, room.sim_time_s, room.true_offsets_m
        impossible = room.impossible
        true_anchors: AnchorSet | None = sc.anchors
    else:
        ids = parse_ids(args.ids, "--ids") if args.ids else DEFAULT_IDS
        req = LocalizeRequest(random.SystemRandom().randrange(1, 256), ids, args.rangings, args.pair_timeout_ms,
                              timeout=args.timeout)
        with BaseStationLink.open(args.port, args.baud) as link:
            result = _localize(link, req, args.quiet)
        sim_time, true_anchors, true_offsets = None, None, {}
        readings, impossible = plausible.in_range(result.readings)
        cal = calibrate(readings, ids, options)

    print(summary(cal, result, sim_time))
    note = plausible.dropped_note(impossible)
    if note:
        print(f"warning: {note}")
    problem = plausible.problem(cal)
    if problem:  # no anchors file from distances no room can have
        raise CalibrationError(problem)
    extra: dict[str, Any] = {}
    if sim_time is not None:
        extra["sim_time_s"] = round(sim_time, 4)
    if true_anchors is not None:
        extra["truth"] = _truth(cal, true_anchors, true_offsets)
        print(_truth_lines(extra["truth"]))
    bias = pair_bias(cal)
    if args.write_bias and not bias:
        raise CalibrationError(f"--write-bias: the pairs give no antenna-delay offsets ({cal.delays.note})")
    for line in pair_bias_lines(cal, args.out if args.write_bias else None):
        print(line)
    extra["pair_bias"] = {"written": bool(args.write_bias),
                          "anchors": {str(a): {"const_m": round(b, 5), "std_m": round(sd, 5)}
                                      for a, (b, sd) in bias.items()}}
    if args.out:
        # a tenth of a millimetre is far below what ranging resolves, and keeps the file readable
        anchors = AnchorSet(cal.anchors.ids, np.round(cal.anchors.positions, 4))
        if args.write_bias:
            terms = {a: AnchorBias(const_m=round(b, 5)) for a, (b, _) in bias.items() if a in anchors}
            anchors = AnchorSet(anchors.ids, anchors.positions,
                                RangeBiasModel.from_terms(terms, dict(zip(anchors.ids, anchors.positions))))
        save_anchors(args.out, anchors)
        print(f"anchors file written: {args.out}")
    if args.host_config:
        write_host_config(args.host_config, cal.offsets_applied, cal.delays.note, cal.position_std_m)
        print(f"host settings written: {args.host_config}")
    write_json(args.json, to_json(cal, result, extra))
    if len(cal.anchors) < 4:
        raise CalibrationError(f"only {len(cal.anchors)} anchors located: a flight needs 4 (see the table above)")
    return 0
