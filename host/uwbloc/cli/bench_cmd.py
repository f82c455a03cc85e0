"""`uwbloc bench`: the speed targets, each against a baseline measured in the same run."""
from __future__ import annotations

import argparse
from typing import Any

from uwbloc.fileio import write_json



def add_parser(sub: Any) -> None:
    p = sub.add_parser("bench", help="benchmarks: solver vs scipy and numpy, pipeline CPU, simulation speed",
                       description="Time the Gauss-Newton solver against scipy.optimize.least_squares (method lm) "
                                   "and a plain numpy Gauss-Newton on the same problems with the same tolerance, the "
                                   "host pipeline's CPU per poll, the packet decode against compiled construct, and "
                                   "the simulation's speed; every figure is a ratio against a baseline measured in "
                                   "this run.")
    p.add_argument("--json", metavar="FILE", help="write the figures as JSON ('-' for stdout)")
    p.add_argument("--seconds", type=float, default=10.0, metavar="S",
                   help="simulated seconds per benchmark (default 10)")
    p.add_argument("--problems", type=int, default=1000, metavar="N", help="solver problems (default 1000)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from uwbloc.bench import solver_bench, system_bench

    from .errors import UserError
    if args.seconds <= 0 or args.problems <= 0:
        raise UserError("--seconds and --problems must be > 0")
    try:
        import scipy  # noqa: F401
    except ImportError:
        raise UserError("the solver benchmark compares against scipy: pip install scipy") from None
    out: dict[str, Any] = {}
    out.update(solver_bench.run(print, problems=args.problems, seconds=args.seconds))
    out.update(system_bench.run(print, seconds=args.seconds))
    # The solver's ratios against its baselines are reported as measured, without a target.
    sim = out["sim_speed_x"]
    ekf = out["pipeline"][0]
    checks = [("pipeline < 1% of one core at 15 ms", ekf["core_share_at_15ms"] < 0.01),
              ("simulation >= 20x real time", sim >= 20)]
    for name, ok in checks:
        print(f"  [{'met' if ok else 'MISSED'}] {name}")
    out["targets"] = {name: ok for name, ok in checks}
    write_json(args.json, out)
    return 0
