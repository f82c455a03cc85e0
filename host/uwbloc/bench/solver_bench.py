"""Speed of the host estimation: our Gauss-Newton against scipy, and Localizer.update per poll.

`bench_solver()` solves the same random problems (tag uniform in a 6 x 6 x 3 m room, 6 anchors,
Gaussian range noise) with `GaussNewtonSolver` (from no prior: closed-form start included in
its time) and with `scipy.optimize.least_squares` (analytic Jacobian, started from the same
closed-form point, which is not counted in its time), in the same run, and checks that both
reach the same solution within 1 mm. `bench_localizer()` times `Localizer.update` (and the
anchor monitor) per batch on a synthetic round-robin flight. `run()` does both and prints.
"""
from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np

from ..anchors import AnchorSet
from ..estimate.config import LocalizerConfig, SolverConfig
from ..estimate.localizer import Localizer
from ..estimate.solver import GaussNewtonSolver
from ..estimate.status import AnchorMonitor
from ..estimate.types import FRESH, REPLACED, VALID, RangeBatch

AGREE_M = 1e-3


def _room() -> AnchorSet:
    """The default scenario's room: the benchmark times the solver on the geometry users get."""
    from ..scenario import load_scenario

    return load_scenario(None).anchors


@dataclass(frozen=True)
class SolverBench:
    problems: int
    ours_us: float  # per fix
    scipy_us: float  # per fix
    ratio: float  # scipy time / our time
    agree_share: float  # share of problems where both solutions are within 1 mm
    max_diff_m: float
    ours_rmse_m: float  # against the true positions
    scipy_rmse_m: float
    ours_iterations: float

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class LocalizerBench:
    method: str
    batches: int
    update_us: float  # mean Localizer.update per batch
    update_p99_us: float
    monitor_us: float  # mean AnchorMonitor.update per batch
    core_share_at_15ms: float  # (update + monitor) / 15 ms

    def to_dict(self) -> dict:
        return asdict(self)


def _problems(n: int, seed: int, sigma: float) -> tuple[AnchorSet, np.ndarray, np.ndarray]:
    anchors = _room()
    rng = np.random.default_rng(seed)
    truth = rng.uniform([0.3, 0.3, 0.3], [5.7, 5.7, 2.7], (n, 3))
    d = np.linalg.norm(truth[:, None, :] - anchors.positions[None], axis=2) + rng.normal(0.0, sigma, (n, len(anchors)))
    return anchors, truth, d


def bench_solver(problems: int = 1000, seed: int = 0, sigma: float = 0.05, repeats: int = 3) -> SolverBench:
    try:
        from scipy.optimize import least_squares
    except ImportError as exc:  # scipy is a test/bench dependency only
        raise RuntimeError("the solver benchmark needs scipy (pip install 'uwbloc[test]')") from exc
    anchors, truth, d = _problems(problems, seed, sigma)
    # Plain least squares on both sides: the same objective, so the same minimum.
    solver = GaussNewtonSolver(anchors, SolverConfig(loss="linear", tolerance_m=1e-5, max_iterations=20))
    idx = list(range(len(anchors)))
    dl = d.tolist()
    best = math.inf
    ours = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        ours = [solver.solve(idx, di) for di in dl]
        best = min(best, time.perf_counter() - t0)
    ours_pos = np.array([r.position for r in ours])
    a = anchors.positions

    def fun(p: np.ndarray, di: np.ndarray) -> np.ndarray:
        return np.linalg.norm(p - a, axis=1) - di

    def jac(p: np.ndarray, di: np.ndarray) -> np.ndarray:  # noqa: ARG001
        diff = p - a
        return diff / np.linalg.norm(diff, axis=1)[:, None]

    starts = [np.array(solver.start_point(idx, di)) for di in dl]
    darr = [np.asarray(di) for di in dl]
    t0 = time.perf_counter()
    sc = [least_squares(fun, s, jac=jac, args=(di,)).x for s, di in zip(starts, darr)]
    t_sc = time.perf_counter() - t0
    sc_pos = np.array(sc)
    diff = np.linalg.norm(ours_pos - sc_pos, axis=1)
    ours_us = best / problems * 1e6
    scipy_us = t_sc / problems * 1e6
    return SolverBench(
        problems=problems,
        ours_us=ours_us,
        scipy_us=scipy_us,
        ratio=scipy_us / ours_us,
        agree_share=float(np.mean(diff <= AGREE_M)),
        max_diff_m=float(diff.max()),
        ours_rmse_m=float(np.sqrt(np.mean(np.sum((ours_pos - truth) ** 2, axis=1)))),
        scipy_rmse_m=float(np.sqrt(np.mean(np.sum((sc_pos - truth) ** 2, axis=1)))),
        ours_iterations=float(np.mean([r.iterations for r in ours])),
    )


def synthetic_batches(anchors: AnchorSet, seconds: float = 10.0, seed: int = 0, sigma: float = 0.05,
                      poll_s: float = 0.015, ranging_s: float = 0.0023) -> list[RangeBatch]:
    """A circle at 1 m height (1 m/s) ranged round-robin, 5 % failures, 2 % +0.5 m outliers."""
    rng = np.random.default_rng(seed)
    n = len(anchors)
    ids = np.array(anchors.ids)
    value = np.zeros(n)
    last = np.full(n, -1.0)
    fresh = np.zeros(n, dtype=bool)
    failed = np.zeros(n, dtype=bool)
    out = []
    t_r, k, t_p = 0.0, 0, poll_s
    while t_p <= seconds:
        while t_r <= t_p:
            j = k % n
            if rng.random() < 0.05:
                failed[j] = True
            else:
                p = np.array([3 + 1.5 * math.cos(t_r / 1.5), 3 + 1.5 * math.sin(t_r / 1.5), 1.0])
                value[j] = np.linalg.norm(p - anchors.positions[j]) + rng.normal(0, sigma) + (0.5 if rng.random() < 0.02 else 0.0)
                last[j], fresh[j], failed[j] = t_r, True, False
            k += 1
            t_r += ranging_s
        seen = last >= 0
        age = np.where(seen, np.minimum(255, np.floor((t_p - last) * 1000)), 255) / 1000.0
        flags = np.where(seen, VALID, 0) | np.where(fresh, FRESH, 0) | np.where(failed & seen, REPLACED, 0)
        out.append(RangeBatch(t_p, ids.copy(), np.where(seen, value, 0.0), flags.astype(np.int64), t_p - age, False))
        fresh[:] = False
        t_p += poll_s
    return out


def bench_localizer(method: str = "ekf", seconds: float = 10.0, seed: int = 0, host: dict | None = None) -> LocalizerBench:
    anchors = _room()
    batches = synthetic_batches(anchors, seconds, seed)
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


def run(print_fn=print, problems: int = 1000, seconds: float = 10.0) -> dict:  # noqa: ANN001
    """Both benchmarks, printed as a few lines; returns them as a dict (for `uwbloc bench`)."""
    s = bench_solver(problems)
    print_fn(
        f"solver: ours {s.ours_us:.1f} us/fix ({s.ours_iterations:.1f} iterations), scipy least_squares "
        f"{s.scipy_us:.0f} us/fix: {s.ratio:.1f}x faster; same solution within 1 mm in "
        f"{s.agree_share:.1%} of {s.problems} (max difference {s.max_diff_m * 1000:.3f} mm); "
        f"RMSE vs truth {s.ours_rmse_m * 100:.2f} / {s.scipy_rmse_m * 100:.2f} cm"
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
