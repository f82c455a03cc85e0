"""`uwbloc tune`: choose filter parameters on a recording against its ground truth (seed 5.3)."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from uwbloc.fileio import check_paths, make_folder, write_json
from uwbloc.host_settings import load_host_config, read_host_section
from uwbloc.recording import RECORDING_READS, recorded_host_mapping
from uwbloc.tune import BY_METHOD, TuneResult, tune_recording, write_config



def add_parser(sub: Any) -> None:
    p = sub.add_parser("tune", help="tune the localizer's filter parameters on a recording",
                       description="Replay a recording's ranges (ranges.csv) through the host pipeline with many "
                                   "settings of the localizer's filters and score each against truth.csv, as "
                                   "`uwbloc replay --truth` does; report the best and draw the error against each "
                                   "parameter. Method seed tunes w, v (distance filter), w', v' (position "
                                   "filter), eq. 5.2's threshold and rho; ekf its motion and range noise, gate and "
                                   "offset walk; solver its position filter and robust loss.")
    p.add_argument("recording", metavar="RECORDING", help="a recording folder with ranges.csv and truth.csv")
    p.add_argument("--config", metavar="FILE", help="host settings to start from (YAML with a `host:` section)")
    p.add_argument("--method", choices=tuple(BY_METHOD), help="tune this method (default: the config's, else ekf)")
    p.add_argument("--write", metavar="FILE", help="write the chosen settings as a host settings file, for "
                                                   "`uwbloc run|sim|replay --config FILE`")
    p.add_argument("--json", metavar="FILE", help="write the result as JSON ('-' for stdout)")
    p.add_argument("--out", metavar="DIR", help="where the figure goes (default: the recording folder)")
    p.add_argument("--no-plots", action="store_true", help="no figure")
    p.add_argument("--max-passes", type=int, default=4, metavar="N", help="passes over the parameters (default 4)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=run)


def base_mapping(path: str | None, recording: str) -> tuple[dict[str, Any], str]:
    """The `host:` mapping to start from, and where it came from: --config (checked by the same
    reader as --config everywhere), else the recording's scenario, else the defaults."""
    if path is not None:
        load_host_config(path)
        return read_host_section(path), path
    recorded = recorded_host_mapping(recording)
    if recorded is not None:
        return recorded, "the host section of the recording's scenario (meta.json)"
    return {}, "the default settings"


def summary(result: TuneResult) -> str:
    s = result.search
    state = f"converged after {s.passes} passes" if s.converged else f"stopped after {s.passes} passes"
    lines = [f"uwbloc tune: {result.recording}, method {result.method}: {s.evaluations} settings in "
             f"{result.seconds:.1f} s ({state})",
             f"  {'parameter':<44} {'start':>10} {'chosen':>10}"]
    for p in result.params:
        lines.append(f"  {p.symbol + '  ' + p.key:<44} {s.start[p.key]:>10.3g} {s.best[p.key]:>10.3g}")
    lines.append(f"  {'rmse (cm)':<14} {'x':>6} {'y':>6} {'z':>6} {'3d':>6} {'p95':>6}  poses")
    for label, sc in (("start", s.start_score), ("chosen", s.best_score)):
        r = sc.metrics["rmse_m"]
        lines.append(f"  {label:<14} {r['x'] * 100:6.2f} {r['y'] * 100:6.2f} {r['z'] * 100:6.2f} "
                     f"{r['3d'] * 100:6.2f} {sc.metrics['p95_m'] * 100:6.2f}  {sc.scored}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    if args.max_passes < 1:
        from .errors import UserError
        raise UserError(f"--max-passes must be >= 1, not {args.max_passes}")
    recorded = {f"the recording's {name}": Path(args.recording) / name for name in RECORDING_READS}
    check_paths({"--config": args.config, **recorded}, {"--write": args.write, "--json": args.json})
    report = None if args.quiet else (lambda line: print(f"tune: {line}", file=sys.stderr, flush=True))
    mapping, source = base_mapping(args.config, args.recording)
    result = tune_recording(args.recording, mapping, args.method, args.max_passes, report=report, base_source=source)
    print(summary(result))
    if args.write:
        write_config(args.write, result)
        print(f"  wrote {args.write}: use it with `uwbloc sim|replay|run --config {args.write}`")
    if not args.no_plots:
        from uwbloc.plots import style
        from uwbloc.plots.tuning import plot_tuning

        out = Path(args.out or args.recording)
        make_folder(out, "--out")
        path = style.save(plot_tuning(result, Path(args.recording).resolve().name), out / f"tune_{result.method}.png")
        print(f"  figure: {path}")
    write_json(args.json, result.to_dict())
    return 0
