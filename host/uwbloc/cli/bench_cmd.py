"""`uwbloc bench [system|classroom]`: the speed targets, each against a baseline measured in the
same run."""
from __future__ import annotations

import argparse
from typing import Any

from uwbloc.fileio import write_json
from uwbloc.limits import MAX_BENCH_PROBLEMS, MAX_BENCH_S, MAX_SIM_S, MAX_STUDENTS

from .bounds import count, seconds

def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "bench", help="benchmarks: solver vs scipy and numpy, pipeline CPU, simulation speed; classroom",
        description="system (default): time the Gauss-Newton solver against scipy.optimize.least_squares "
                    "(method lm) and a plain numpy Gauss-Newton on the same problems with the same tolerance, the "
                    "host pipeline's CPU per poll, the packet decode against compiled construct, and the "
                    "simulation's speed; every figure is a ratio against a baseline measured in this run. "
                    "classroom: a simulated course of --students station processes for --duration seconds (poses "
                    "lost, student-to-teacher latency against raw Zenoh under the same load, the teacher's CPU, the "
                    "dashboard's rate), then the faults of a course, each timed. Every figure is printed with its "
                    "target.")
    p.add_argument("suite", nargs="?", choices=("system", "classroom"), default="system",
                   help="what to measure (default: system)")
    p.add_argument("--json", metavar="FILE", help="write the figures as JSON ('-' for stdout)")
    p.add_argument("--seconds", type=seconds(MAX_BENCH_S), default=10.0, metavar="S",
                   help=f"simulated seconds per benchmark (default 10, at most {MAX_BENCH_S:g})")
    p.add_argument("--problems", type=count(1, MAX_BENCH_PROBLEMS), default=1000, metavar="N",
                   help="solver problems (default 1000)")
    p.add_argument("--memory", type=seconds(MAX_SIM_S), nargs="?", const=3600.0, metavar="S",
                   help="instead: the daemon's resident memory over S simulated seconds (default 3600) on "
                        "sim://?fast, after 60 s against the end (target: within 10 %%)")
    p.add_argument("--students", type=count(1, MAX_STUDENTS), default=10, metavar="N",
                   help=f"classroom: stations (default 10, at most {MAX_STUDENTS})")
    p.add_argument("--duration", type=seconds(MAX_BENCH_S), default=60.0, metavar="S",
                   help="classroom: the measurement window (default 60 s)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from .errors import UserError

    if args.suite == "classroom":
        return _classroom(args)
    from uwbloc.bench import memory_bench, solver_bench, system_bench

    if args.memory is not None:
        if args.memory <= 60:
            raise UserError(f"--memory {args.memory:g}: the baseline is the memory after 60 s; run longer")
        figures = memory_bench.run(print, args.memory)
        ok = figures["memory"]["ratio"] <= memory_bench.TARGET_RATIO
        print(f"  [{'met' if ok else 'MISSED'}] resident memory at the end within 10 % of the 60 s figure")
        figures["targets"] = {"memory within 10 %": ok}
        write_json(args.json, figures)
        return 0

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


def _classroom(args: argparse.Namespace) -> int:
    from uwbloc.bench import classroom_bench

    from .errors import UserError
    if not 2 <= args.students <= 32:
        raise UserError(f"--students must be 2-32, not {args.students}")
    if not args.duration >= 5:
        raise UserError(f"--duration must be >= 5 seconds, not {args.duration}")
    out = classroom_bench.run(print, students=args.students, duration_s=args.duration)
    write_json(args.json, out)
    return 0
