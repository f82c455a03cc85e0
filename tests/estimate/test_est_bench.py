"""The benchmark runs and compares like with like. Its timings are checked by running
`uwbloc bench` (figures against a baseline measured in the same run), never by a test."""
from __future__ import annotations

from uwbloc.bench.solver_bench import bench_localizer, bench_solver, run


def test_solver_bench_same_solutions() -> None:
    r = bench_solver(problems=100, repeats=1)
    assert r.agree_share == 1.0 and r.max_diff_m < 1e-3
    assert abs(r.ours_rmse_m - r.scipy_rmse_m) < 1e-4
    assert r.ours_us > 0 and r.scipy_us > 0


def test_localizer_bench_and_run_output() -> None:
    b = bench_localizer("ekf", seconds=1.0)
    assert b.batches == 66 and b.update_us > 0 and b.core_share_at_15ms > 0
    lines: list[str] = []
    out = run(lines.append, problems=50, seconds=0.5)
    assert len(lines) == 4 and "faster" in lines[0] and "Localizer.update (ekf)" in lines[1]
    assert set(out) == {"solver", "localizer"} and len(out["localizer"]) == 3
