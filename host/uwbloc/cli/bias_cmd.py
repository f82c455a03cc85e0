"""`uwbloc calibrate bias`: fit each anchor's range bias against motion-capture truth and write it
into the anchors file (docs/calibration.md, "Range bias")."""
from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from uwbloc.anchors import AnchorSet, load_anchors, save_anchors
from uwbloc.calibrate.bias import DEFAULT_SPLIT, BiasCalibration, BiasOptions, fit_bias, pair_with_truth
from uwbloc.calibrate.bias_report import summary, to_json
from uwbloc.fileio import check_paths, write_json
from uwbloc.recording import load_ranges, load_truth

from .errors import UserError

PLOT_FORMATS = ("png", "svg", "pdf")


def add_parser(verbs: Any) -> None:
    p = verbs.add_parser(
        "bias", prog="uwbloc calibrate bias", help="fit each anchor's range bias against motion-capture truth",
        usage="uwbloc calibrate bias --anchors FILE --ranges FILE --truth FILE [--out FILE] [options]",
        description="Pair every good ranging (ranges.csv: t_ms,anchor_id,distance_m) with the true distance from "
                    "the motion-capture track (truth.csv: t_ms,x_m,y_m,z_m), fit each anchor's bias (measured - "
                    "true) as a constant plus the elevation, azimuth and distance terms that cross-validation over "
                    "time blocks supports, robust to blocked paths, on the session before T; report it on the part "
                    f"after T (held out). Default T: {DEFAULT_SPLIT:.0%} of the session. The output is the anchors "
                    "file with x, y, z unchanged and each anchor's model in a `range_bias` key (cfclient ignores it); "
                    "sim --anchors, replay and run apply it.")
    p.add_argument("--anchors", required=True, metavar="FILE", help="the anchors file the session was flown on")
    p.add_argument("--ranges", required=True, metavar="FILE", help="ranges.csv of the session (raw tag readings)")
    p.add_argument("--truth", required=True, metavar="FILE", help="truth.csv of the session (t_ms,x_m,y_m,z_m)")
    p.add_argument("--out", metavar="FILE", help="the anchors file to write, with the range-bias model (without it: "
                                                 "the per-anchor bias against truth is reported, nothing written)")
    p.add_argument("--until-s", type=float, metavar="T",
                   help=f"fit on the first T seconds of the session, hold out the rest (default: "
                        f"{round(DEFAULT_SPLIT * 100)}%% of it; beyond its end: fit all, hold out nothing)")
    p.add_argument("--min-readings", type=int, default=BiasOptions.min_readings, metavar="N",
                   help="good readings with truth each anchor needs before T")
    p.add_argument("--json", metavar="FILE",
                   help="write the fit and the per-anchor statistics as JSON ('-' for stdout)")
    p.add_argument("--plot", metavar="FILE", help="draw range error against elevation per anchor (.png, .svg, .pdf)")
    p.set_defaults(func=run)


def _check_outputs(args: argparse.Namespace) -> None:
    check_paths({"--anchors": args.anchors, "--ranges": args.ranges, "--truth": args.truth},
                {"--out": args.out, "--json": args.json, "--plot": args.plot})
    for out in (args.out, args.json if args.json != "-" else None, args.plot):
        if out is not None and not Path(out).parent.is_dir():
            raise UserError(f"cannot write {out}: no directory {Path(out).parent}")
    if args.plot is not None and Path(args.plot).suffix[1:] not in PLOT_FORMATS:
        raise UserError(f"--plot {args.plot}: the file name must end in .{', .'.join(PLOT_FORMATS)}")
    if args.min_readings < 2:
        raise UserError(f"--min-readings must be at least 2, not {args.min_readings}")


def _header(args: argparse.Namespace, cal: BiasCalibration) -> str:
    return (f"Written by `uwbloc calibrate bias` from {Path(args.ranges).name} and {Path(args.truth).name}: "
            f"x, y, z as in {Path(args.anchors).name};\n"
            f"range_bias fitted on the first {cal.split_s - cal.session.start_s:.2f} s of the session "
            "(bias = measured - true range, subtracted by the host; docs/calibration.md)")


def _plot(cal: BiasCalibration, anchors: AnchorSet, args: argparse.Namespace) -> None:
    from uwbloc.plots.bias import draw_bias_elevation, panels_of
    from uwbloc.plots.data import RunData
    from uwbloc.plots.style import save

    data = RunData(name=Path(args.ranges).name, source="calibrate bias", anchors=cal.anchors_with_model(anchors),
                   estimates=None)
    split = cal.split_s if cal.held_part is not None else None
    t = f"{cal.split_s - cal.session.start_s:.1f}"
    detail = (f"fitted model in black; fit on the first {t} s, the rest held out (hollow)" if split is not None
              else "fitted model in black; fit on the whole session")
    fig = draw_bias_elevation(data, panels_of(cal.session, cal.predicted_m, cal.excluded, split), detail)
    save(fig, Path(args.plot))  # atomically


def _write_anchors(cal: BiasCalibration, anchors: AnchorSet, args: argparse.Namespace) -> None:
    save_anchors(args.out, cal.anchors_with_model(anchors), _header(args, cal))
    check = load_anchors(args.out)  # what the pipeline will read
    if check.range_bias != cal.model or check != cal.anchors_with_model(anchors):
        raise RuntimeError(f"{args.out}: the written file does not read back as the fitted model")
    print(f"anchors file written: {args.out} (x, y, z unchanged; range_bias per anchor)")


def run(args: argparse.Namespace) -> int:
    _check_outputs(args)
    anchors = load_anchors(args.anchors)
    log = load_ranges(args.ranges, anchors.ids)
    session = pair_with_truth(anchors, log, load_truth(args.truth))
    cal = fit_bias(anchors, session, BiasOptions(until_s=args.until_s, min_readings=args.min_readings))
    print(summary(cal, "uwbloc calibrate bias"))
    if anchors.range_bias is not None:
        print(f"note: {args.anchors} already had a range-bias model ({anchors.range_bias.describe()}); "
              "the fit replaces it (it used the raw ranges)")
    if args.out:
        _write_anchors(cal, anchors, args)
    else:
        print("no --out: nothing written")
    if args.plot:
        _plot(cal, anchors, args)
        print(f"figure written: {args.plot}")
    if args.json:
        write_json(args.json, to_json(cal) | {"output": args.out})  # output None: nothing written
    return 0

