"""The benchmark runs and compares like with like. Its timings are checked by running
`uwbloc bench` (figures against a baseline measured in the same run), never by a test."""
from __future__ import annotations

import numpy as np
import pytest

from uwbloc.bench.solver_bench import bench_localizer, bench_solver, run


def test_solver_bench_same_solutions() -> None:
    r = bench_solver(problems=100, repeats=1)
    assert r.agree_share == 1.0 and r.max_diff_m < 1e-3  # ours, scipy's lm and plain numpy agree
    assert abs(r.ours_rmse_m - r.scipy_rmse_m) < 1e-4
    assert r.ours_us > 0 and r.scipy_lm_us > 0 and r.numpy_gn_us > 0
    assert r.scipy_ratio == pytest.approx(r.scipy_lm_us / r.ours_us)
    assert r.numpy_ratio == pytest.approx(r.numpy_gn_us / r.ours_us)


def test_scipy_runs_lm_and_stops_at_our_tolerance() -> None:
    """Matched tolerances: from our own answer, scipy's lm stops at once instead of iterating on
    (its default tolerances would take it far below the millimetre we stop at)."""
    from scipy.optimize import least_squares

    from uwbloc.bench.solver_bench import TOLERANCE_M, _room

    r = bench_solver(problems=20, repeats=1)
    assert 1.0 <= r.scipy_evaluations < 20 and r.ours_iterations <= 20
    a = _room().positions
    p = np.array([2.0, 3.0, 1.0])
    d = np.linalg.norm(p - a, axis=1)
    sol = least_squares(lambda x: np.linalg.norm(x - a, axis=1) - d, p + 1e-3, method="lm",
                        xtol=TOLERANCE_M / np.linalg.norm(p), ftol=1e-15, gtol=1e-15)
    assert np.linalg.norm(sol.x - p) < 10 * TOLERANCE_M


def test_localizer_bench_and_run_output() -> None:
    b = bench_localizer("ekf", seconds=1.0)
    assert b.batches == 66 and b.update_us > 0 and b.core_share_at_15ms > 0
    lines: list[str] = []
    out = run(lines.append, problems=50, seconds=0.5)
    assert len(lines) == 4 and "scipy least_squares lm" in lines[0] and "numpy Gauss-Newton" in lines[0]
    assert "Localizer.update (ekf)" in lines[1]
    assert set(out) == {"solver", "localizer"} and len(out["localizer"]) == 3


def test_decode_bench_compares_with_the_compiled_parser() -> None:
    from uwbloc.bench.system_bench import bench_decode
    from uwbloc.protocol import generated

    assert type(generated._CS_APP_DISTANCES).__name__ == "Compiled"  # the baseline is compiled construct
    r = bench_decode(repeats=1, number=50)
    assert r["decode_us"] > 0 and r["compiled_construct_us"] > 0
    assert r["decode_over_parse"] == pytest.approx(r["decode_us"] / r["compiled_construct_us"])
