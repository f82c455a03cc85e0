"""`uwbloc replay`: recorded ranges through the same host pipeline as a live flight."""
from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from uwbloc.anchors import load_anchors
from uwbloc.outputs import check_paths
from uwbloc.replay import load_ranges, load_truth, run_replay, truth_at
from uwbloc.report import table

from .config_file import load_host_config
from .errors import UserError
from .plot_cmd import replay_plots_dir
from .progress import Progress
from .sim_cmd import write_json


def add_parser(sub: Any) -> None:
    p = sub.add_parser("replay", help="run recorded ranges through the pipeline",
                       description="Feed a tag's ranging log (t_ms,anchor_id,distance_m; 0 = bad reading) into "
                                   "the onboard distance table, poll it every period and localize, as live. "
                                   "With --truth (t_ms,x_m,y_m,z_m) the accuracy is scored as in `uwbloc sim`.")
    p.add_argument("--anchors", required=True, metavar="FILE", help="anchors file (YAML id -> {x, y, z})")
    p.add_argument("--ranges", required=True, metavar="FILE", help="ranges.csv")
    p.add_argument("--truth", metavar="FILE", help="truth.csv, to score the estimates")
    p.add_argument("--out", required=True, metavar="FILE", help="estimates.csv to write (t_ms,x_m,y_m,z_m)")
    p.add_argument("--config", metavar="FILE", help="host settings (a YAML file with a `host:` section)")
    p.add_argument("--json", metavar="FILE", help="write the metrics as JSON ('-' for stdout)")
    p.add_argument("--no-plots", action="store_true", help="no figures (default: into OUT_plots/ next to --out)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    check_paths({"--anchors": args.anchors, "--ranges": args.ranges, "--truth": args.truth, "--config": args.config},
                {"--out": args.out, "--json": args.json},
                {} if args.no_plots else {"the figures' folder": replay_plots_dir(args.out)})
    anchors = load_anchors(args.anchors)
    settings = load_host_config(args.config)
    log = load_ranges(args.ranges, anchors.ids)
    truth = None
    if args.truth:
        times, positions = load_truth(args.truth)
        if times[-1] < log.t_s[0] or times[0] > log.t_s[-1]:
            raise UserError(f"--truth {args.truth} covers t_ms {times[0] * 1e3:.0f}-{times[-1] * 1e3:.0f}, the ranges "
                            f"{log.t_s[0] * 1e3:.0f}-{log.t_s[-1] * 1e3:.0f}: no time in common, nothing to score")
        truth = truth_at(times, positions)
    progress = Progress("replay", float(log.t_s[-1] - log.t_s[0]), enabled=not args.quiet)
    metrics = run_replay(anchors, log, settings, args.out, truth, lambda done, total: progress.update(done))
    progress.done()
    print(table(metrics, f"uwbloc replay: {args.ranges}, {len(log.t_s)} ranges, {metrics['poses']} estimates -> {args.out}"))
    write_json(metrics, args.json)
    if not args.no_plots:  # the figures of the replay, next to its estimates (uwbloc plot)
        from uwbloc.plots import replay_data

        from .plot_cmd import write_plots
        name = f"{Path(args.ranges).resolve().parent.name}/{Path(args.ranges).name}"
        data = replay_data(name, anchors, log, args.out, args.truth, metrics, settings.localizer.method)
        write_plots(data, replay_plots_dir(args.out), listing=False, quiet=args.quiet)
    return 0


