"""Speed of the host estimation: our Gauss-Newton against two baselines, and
Localizer.update per poll.

`bench_solver()` solves the same random problems (`synthetic.random_fixes`: tag uniform in the
default scenario's room, Gaussian range noise) three ways, each the best of `repeats` runs:
`GaussNewtonSolver` (from no prior: its closed-form start is included in its time);
`scipy.optimize.least_squares(method="lm")` (MINPACK's Levenberg-Marquardt, analytic Jacobian)
and a plain numpy Gauss-Newton (normal equations, np.linalg.solve), both started from the same
closed-form point, which is not counted in their time, and both stopped at the same step size
as ours (scipy: xtol = our tolerance / |x|, its other tests off). All three must reach the same
solution within 1 mm. The ratios are printed as they come: there is no target.
`bench_localizer()` times `Localizer.update` (and the anchor monitor) per batch on a synthetic
round-robin flight (`synthetic.simulate`). `run()` does both and prints.
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ..anchors import AnchorSet
from ..estimate.config import LocalizerConfig, SolverConfig
from ..estimate.localizer import Localizer
from ..estimate.solver import GaussNewtonSolver
from ..estimate.status import AnchorMonitor
from .synthetic import SimConfig, random_fixes, simulate

AGREE_M = 1e-3
TOLERANCE_M = 1e-5   # the step size every method stops at
MAX_ITERATIONS = 20


def _room() -> AnchorSet:
    """The default scenario's room: the benchmark times the solver on the geometry users get."""
    from ..scenario import load_scenario

    return load_scenario(None).anchors


@dataclass(frozen=True)
class SolverBench:
    problems: int
    repeats: int              # each method's time is its best of this many runs
    ours_us: float            # per fix, best of the repeats
    scipy_lm_us: float
    numpy_gn_us: float
    scipy_ratio: float        # scipy time / our time
    numpy_ratio: float        # numpy time / our time
    agree_share: float        # share of problems where all three are within 1 mm of ours
    max_diff_m: float
    ours_rmse_m: float        # against the true positions
    scipy_rmse_m: float
    ours_iterations: float
    scipy_evaluations: float  # residual evaluations per fix

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class LocalizerBench:
    method: str
    batches: int
    update_us: float  # mean Localizer.update per batch
    update_p99_us: float
    monitor_us: float  # mean AnchorMonitor.update per batch
    core_share_at_15ms: float  # (update + monitor) / 15 ms

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _best(fn: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    best, out = math.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def numpy_gauss_newton(a: np.ndarray, d: np.ndarray, p: np.ndarray, tol: float = TOLERANCE_M,
                       max_iterations: int = MAX_ITERATIONS) -> np.ndarray:
    """The textbook loop in numpy: the baseline the hand-written floats must beat."""
    for _ in range(max_iterations):
        diff = p - a
        rng = np.linalg.norm(diff, axis=1)
        jac = diff / rng[:, None]
        step = np.linalg.solve(jac.T @ jac, jac.T @ (d - rng))
        p = p + step
        if step @ step < tol * tol:
            break
    return p


def bench_solver(problems: int = 1000, seed: int = 0, sigma: float = 0.05, repeats: int = 5) -> SolverBench:
    try:
        from scipy.optimize import least_squares
    except ImportError as exc:  # scipy is a test/bench dependency only
        raise RuntimeError("the solver benchmark needs scipy (pip install 'uwbloc[test]')") from exc
    anchors = _room()
    truth, d = random_fixes(anchors, problems, seed, sigma)
    # Plain least squares for all: the same objective, so the same minimum.
    solver = GaussNewtonSolver(anchors, SolverConfig(loss="linear", tolerance_m=TOLERANCE_M,
                                                     max_iterations=MAX_ITERATIONS))
    idx = list(range(len(anchors)))
    dl = d.tolist()
    t_ours, ours = _best(lambda: [solver.solve(idx, di) for di in dl], repeats)
    ours_pos = np.array([r.position for r in ours])
    a = anchors.positions

    def fun(p: np.ndarray, di: np.ndarray) -> np.ndarray:
        return np.linalg.norm(p - a, axis=1) - di

    def jac(p: np.ndarray, di: np.ndarray) -> np.ndarray:  # noqa: ARG001
        diff = p - a
        return diff / np.linalg.norm(diff, axis=1)[:, None]

    starts = [np.array(solver.start_point(idx, di)) for di in dl]
    darr = [np.asarray(di) for di in dl]
    xtols = [TOLERANCE_M / max(float(np.linalg.norm(s)), 1e-9) for s in starts]
    t_scipy, sc = _best(lambda: [least_squares(fun, s, jac=jac, args=(di,), method="lm", xtol=xt,
                                               ftol=1e-15, gtol=1e-15)
                                 for s, di, xt in zip(starts, darr, xtols)], repeats)
    t_numpy, npg = _best(lambda: [numpy_gauss_newton(a, di, s) for s, di in zip(starts, darr)], repeats)
    sc_pos = np.array([r.x for r in sc])
    diff = np.maximum(np.linalg.norm(ours_pos - sc_pos, axis=1), np.linalg.norm(ours_pos - np.array(npg), axis=1))
    us = 1e6 / problems
    return SolverBench(
        problems=problems,
        repeats=repeats,
        ours_us=t_ours * us,
        scipy_lm_us=t_scipy * us,
        numpy_gn_us=t_numpy * us,
        scipy_ratio=t_scipy / t_ours,
        numpy_ratio=t_numpy / t_ours,
        agree_share=float(np.mean(diff <= AGREE_M)),
        max_diff_m=float(diff.max()),
        ours_rmse_m=float(np.sqrt(np.mean(np.sum((ours_pos - truth) ** 2, axis=1)))),
        scipy_rmse_m=float(np.sqrt(np.mean(np.sum((sc_pos - truth) ** 2, axis=1)))),
        ours_iterations=float(np.mean([r.iterations for r in ours])),
        scipy_evaluations=float(np.mean([r.nfev for r in sc])),
    )


def bench_localizer(method: str = "ekf", seconds: float = 10.0, seed: int = 0,
                    host: dict[str, Any] | None = None) -> LocalizerBench:
    anchors = _room()
    batches = simulate(SimConfig(duration_s=seconds, seed=seed), anchors).batches
    cfg = LocalizerConfig.from_mapping({"method": method, **(host or {})})
    loc = Localizer(cfg, anchors)
    mon = AnchorMonitor(anchors.ids, cfg.monitor)
    for b in batches[:50]:  # warm caches (batch maps, solver subsets)
        loc.update(b)
    loc.reset()
    times = []
    mon_total = 0.0
    perf = time.perf_counter
    for b in batches:
        t0 = perf()
        est = loc.update(b)
        t1 = perf()
        mon.update(b, est)
        t2 = perf()
        times.append(t1 - t0)
        mon_total += t2 - t1
    arr = np.array(times) * 1e6
    mon_us = mon_total / len(batches) * 1e6
    return LocalizerBench(
        method=method,
        batches=len(batches),
        update_us=float(arr.mean()),
        update_p99_us=float(np.percentile(arr, 99)),
        monitor_us=mon_us,
        core_share_at_15ms=float((arr.mean() + mon_us) / 15000.0),
    )


def run(print_fn: Callable[[str], None] = print, problems: int = 1000, seconds: float = 10.0) -> dict[str, Any]:
    """Both benchmarks, printed as a few lines; returns them as a dict (for `uwbloc bench`)."""
    s = bench_solver(problems)
    print_fn(
        f"solver: ours {s.ours_us:.1f} us/fix ({s.ours_iterations:.1f} iterations); "
        f"scipy least_squares lm {s.scipy_lm_us:.0f} us/fix ({s.scipy_evaluations:.1f} evaluations), "
        f"{s.scipy_ratio:.1f}x ours; numpy Gauss-Newton {s.numpy_gn_us:.0f} us/fix, {s.numpy_ratio:.1f}x ours "
        f"(best of {s.repeats}, the same start and step tolerance); same solution within 1 mm in "
        f"{s.agree_share:.1%} of {s.problems} (max difference {s.max_diff_m * 1000:.3f} mm); RMSE vs truth "
        f"{s.ours_rmse_m * 100:.2f} / {s.scipy_rmse_m * 100:.2f} cm"
    )
    loc = []
    for method in ("ekf", "solver", "seed"):
        b = bench_localizer(method, seconds)
        loc.append(b)
        print_fn(
            f"Localizer.update ({method}): {b.update_us:.1f} us/batch (p99 {b.update_p99_us:.0f} us), monitor "
            f"{b.monitor_us:.1f} us: {b.core_share_at_15ms:.2%} of one core at a 15 ms poll"
        )
    return {"solver": s.to_dict(), "localizer": [b.to_dict() for b in loc]}


if __name__ == "__main__":
    run()
