"""`uwbloc replay`: recorded ranges or TDoA through the same host pipeline as a live flight."""
from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from uwbloc.anchors import load_anchors
from uwbloc.fileio import check_paths, write_json
from uwbloc.host_settings import load_host_config
from uwbloc.recording import load_ranges, load_tdoa, load_truth
from uwbloc.replay import run_replay
from uwbloc.replay_tdoa import run_tdoa_replay
from uwbloc.report import table
from uwbloc.truth import TruthTrack

from .bias_note import announce
from .errors import UserError
from .plot_cmd import replay_plots_dir
from .progress import Progress
from .start_point import add_start_argument, start_point


def add_parser(sub: Any) -> None:
    p = sub.add_parser("replay", help="run recorded ranges or TDoA through the pipeline",
                       description="Feed a tag's ranging log (t_ms,anchor_id,distance_m; 0 = bad reading) into "
                                   "the onboard distance table, or a TDoA log (t_ms,anchor_a,anchor_b,tdoa_m; "
                                   "tdoa_m = distance to b minus distance to a) into the onboard TDoA table, poll it "
                                   "every period and localize, as live. With --truth (t_ms,x_m,y_m,z_m) the "
                                   "accuracy is scored as in `uwbloc sim`.")
    p.add_argument("--anchors", required=True, metavar="FILE", help="anchors file (YAML id -> {x, y, z})")
    p.add_argument("--ranges", metavar="FILE", help="ranges.csv")
    p.add_argument("--tdoa", metavar="FILE", help="tdoa.csv (instead of --ranges)")
    add_start_argument(p, "with --tdoa: the take-off point the log starts at (default: a fix from the data)")
    p.add_argument("--truth", metavar="FILE", help="truth.csv, to score the estimates")
    p.add_argument("--out", required=True, metavar="FILE", help="estimates.csv to write (t_ms,x_m,y_m,z_m)")
    p.add_argument("--config", metavar="FILE", help="host settings (a YAML file with a `host:` section)")
    p.add_argument("--json", metavar="FILE", help="write the metrics as JSON ('-' for stdout)")
    p.add_argument("--no-plots", action="store_true", help="no figures (default: into OUT_plots/ next to --out)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if (args.ranges is None) == (args.tdoa is None):
        raise UserError("give one recording: --ranges FILE or --tdoa FILE")
    if args.start is not None and args.tdoa is None:
        raise UserError("--start is for --tdoa replays (a range replay starts from a fix)")
    start = start_point(args.start)
    check_paths({"--anchors": args.anchors, "--ranges": args.ranges, "--tdoa": args.tdoa, "--truth": args.truth,
                 "--config": args.config},
                {"--out": args.out, "--json": args.json},
                {} if args.no_plots else {"the figures' folder": replay_plots_dir(args.out)})
    anchors = load_anchors(args.anchors)
    bias = announce(anchors, args.anchors)
    settings = load_host_config(args.config)
    track = load_truth(args.truth) if args.truth else None
    if args.tdoa is not None:
        tlog = load_tdoa(args.tdoa, anchors.ids)
        source, rows, t_s = args.tdoa, f"{len(tlog.t_s)} TDoA", tlog.t_s
        truth = _scored_by(track, args.truth, t_s)
        progress = Progress("replay", float(t_s[-1] - t_s[0]), enabled=not args.quiet)
        metrics = run_tdoa_replay(anchors, tlog, settings, args.out, truth, start,
                                  lambda done, total: progress.update(done))
        log = None
    else:
        log = load_ranges(args.ranges, anchors.ids)
        source, rows, t_s = args.ranges, f"{len(log.t_s)} ranges", log.t_s
        truth = _scored_by(track, args.truth, t_s)
        progress = Progress("replay", float(t_s[-1] - t_s[0]), enabled=not args.quiet)
        metrics = run_replay(anchors, log, settings, args.out, truth, lambda done, total: progress.update(done))
    metrics["range_bias"] = bias
    progress.done()
    print(table(metrics, f"uwbloc replay: {source}, {rows}, {metrics['poses']} estimates -> {args.out}"))
    write_json(args.json, metrics)
    if not args.no_plots:  # the figures of the replay, next to its estimates (uwbloc plot)
        from uwbloc.plots import replay_data

        from .plot_cmd import write_plots
        name = f"{Path(source).resolve().parent.name}/{Path(source).name}"
        method = "tdoa" if args.tdoa is not None else settings.localizer.method
        data = replay_data(name, anchors, log, args.out, args.truth, metrics, method)
        write_plots(data, replay_plots_dir(args.out), listing=False, quiet=args.quiet)
    return 0


def _scored_by(track: TruthTrack | None, path: str | None, t_s: np.ndarray) -> Callable[[float], Any] | None:
    """The truth to score against; a track sharing no time with the log scores nothing: refused."""
    if track is None:
        return None
    if track.t[-1] < t_s[0] or track.t[0] > t_s[-1]:
        raise UserError(f"--truth {path} covers t_ms {track.t[0] * 1e3:.0f}-{track.t[-1] * 1e3:.0f}, the log "
                        f"{t_s[0] * 1e3:.0f}-{t_s[-1] * 1e3:.0f}: no time in common, nothing to score")
    return track.at
