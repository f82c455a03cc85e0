"""`uwbloc replay --tdoa` as a user runs it: a synthetic TDoA log with truth through the CLI
(the deck's own TDoA table and pages, the host's TDoA pipeline), with and without a take-off
point, and bad input answered with one line and exit code 2."""
from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from uwbloc.anchors import save_anchors
from uwbloc.bench.synthetic import SimConfig, truth
from uwbloc.cli.main import main

from ..estimate.tdoa_synth import TdoaSimConfig, measure, room8
from .test_cli import one_line_error


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("tdoa_replay")
    cfg = TdoaSimConfig(duration_s=8.0, seed=5, loss=0.05)
    m = measure(cfg, room8())
    save_anchors(d / "anchors.yaml", room8())
    with open(d / "tdoa.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(("t_ms", "anchor_a", "anchor_b", "tdoa_m"))
        # the Crazyflie's clock does not start at 0
        w.writerows((f"{1234.5 + t * 1000:.3f}", a, b, f"{z:.4f}") for t, a, b, z in zip(m.t, m.a, m.b, m.tdoa_m))
    ts = np.arange(0.0, 8.0, 0.01)
    with open(d / "truth.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(("t_ms", "x_m", "y_m", "z_m"))
        w.writerows((f"{1234.5 + t * 1000:.3f}", *(f"{v:.5f}" for v in p))
                    for t, p in zip(ts, truth(ts, SimConfig(omega=cfg.omega, height_m=cfg.height_m))))
    return d


def run_replay(d: Path, out: str, *extra: str) -> dict:
    js = d / f"{out}.json"
    argv = ["replay", "--anchors", str(d / "anchors.yaml"), "--tdoa", str(d / "tdoa.csv"), "--truth",
            str(d / "truth.csv"), "--out", str(d / out), "--json", str(js), "--quiet", "--no-plots", *extra]
    assert main(argv) == 0
    return json.loads(js.read_text())


def test_a_tdoa_log_replays_to_the_trajectory(recording: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    m = run_replay(recording, "est.csv")
    out = capsys.readouterr().out
    with capsys.disabled():
        print(f"\nreplay --tdoa, 8 s synthetic log: rmse {m['rmse_m']['3d'] * 100:.1f} cm, per-poll bound "
              f"{m['crlb_rmse_m']['3d'] * 100:.1f} cm, {m['update_rate_hz']:.1f} updates/s, "
              f"host {m['processing_ms']['p50']:.2f} ms per poll")
    assert "TDoA" in out and "per-fix bound" in out
    rows = (recording / "est.csv").read_text().splitlines()
    assert rows[0] == "t_ms,x_m,y_m,z_m" and len(rows) > 500
    assert m["mode"] == "tdoa" and m["rmse_m"]["3d"] < 0.06
    assert m["rmse_m"]["3d"] < m["crlb_rmse_m"]["3d"]  # the filter beats one poll's bound
    assert m["update_rate_hz"] > 60 and m["poll"]["rate_hz"] == pytest.approx(66.7, abs=0.2)
    assert m["tdoa"]["rows_used"] > 0.99 * m["tdoa"]["rows"]
    assert set(m["tdoa"]["pairs"]) >= {"1-2", "2-3", "7-8", "1-8"} and m["tdoa"]["table_evicted_unread"] == 0
    assert m["status"].get("init") == 1


def test_the_take_off_point_starts_the_track(recording: Path) -> None:
    m = run_replay(recording, "est_start.csv", "--start", "3", "3", "1")
    assert "init" not in m["status"] and m["rmse_m"]["3d"] < 0.06 and m["tdoa"]["start"] == [3.0, 3.0, 1.0]
    first = (recording / "est_start.csv").read_text().splitlines()[1].split(",")
    assert np.linalg.norm(np.array(first[1:], dtype=float) - (3, 3, 1)) < 0.1


def test_figures_of_a_tdoa_replay(recording: Path) -> None:
    argv = ["replay", "--anchors", str(recording / "anchors.yaml"), "--tdoa", str(recording / "tdoa.csv"),
            "--truth", str(recording / "truth.csv"), "--out", str(recording / "fig.csv"), "--quiet"]
    assert main(argv) == 0
    plots = recording / "fig_plots"
    assert (plots / "index.html").is_file() and (plots / "trajectory.png").is_file()


def test_bad_tdoa_replays_are_one_line(capsys, recording: Path, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    anchors = str(recording / "anchors.yaml")
    log = tmp_path / "tdoa.csv"
    base = ["replay", "--anchors", anchors, "--tdoa", str(log), "--out", str(tmp_path / "e.csv"), "--quiet"]
    for text, needle in (("t_ms,a,b,d\n", "header"),
                         ("t_ms,anchor_a,anchor_b,tdoa_m\n1,1,9,0.5\n", "anchor 9"),
                         ("t_ms,anchor_a,anchor_b,tdoa_m\n1,2,2,0.5\n", "both 2"),
                         ("t_ms,anchor_a,anchor_b,tdoa_m\n1,1,x,0.5\n", "anchor_b"),
                         ("t_ms,anchor_a,anchor_b,tdoa_m\n1,1,2,near\n", "tdoa.csv:2"),
                         ("t_ms,anchor_a,anchor_b,tdoa_m\n1,1,2,40.0\n", "tdoa_m 40.0"),
                         ("t_ms,anchor_a,anchor_b,tdoa_m\n1,1,2\n", "4 columns"),
                         ("t_ms,anchor_a,anchor_b,tdoa_m\nnan,1,2,0.5\n", "t_ms"),
                         ("t_ms,anchor_a,anchor_b,tdoa_m\n", "no TDoA rows"),
                         ("", "empty")):
        log.write_text(text)
        one_line_error(capsys, base, needle)
    log.write_text("t_ms,anchor_a,anchor_b,tdoa_m\n1,1,2,0.5\n")
    ranges = str(recording / "tdoa.csv")
    one_line_error(capsys, base + ["--ranges", ranges], "one recording")
    one_line_error(capsys, ["replay", "--anchors", anchors, "--out", str(tmp_path / "e.csv")], "one recording")
    one_line_error(capsys, ["replay", "--anchors", anchors, "--ranges", ranges, "--out", str(tmp_path / "e.csv"),
                            "--start", "1", "2", "3"], "--start")
    one_line_error(capsys, base + ["--start", "1", "nan", "3"], "not finite")
    one_line_error(capsys, base + ["--start", "1", "2"], "--start: expected 3 arguments")  # argparse's own
    one_line_error(capsys, base + ["--tdoa", str(tmp_path / "missing.csv")], "missing.csv")
