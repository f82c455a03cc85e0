"""Data safety, bounds: every input has a plausible range and every loop a deadline; absurd
inputs are refused at once, in one line, instead of running for ever or filling the memory."""
from __future__ import annotations

import subprocess
import time
from pathlib import Path

import pytest
import yaml

from uwbloc.anchors import AnchorSet, load_anchors, save_anchors
from uwbloc.inputs import MAX_USD_LOG_BYTES
from uwbloc.scenario import default_mapping

from .conftest import one_line_error, uwbloc
from .fake_base import FakeBase, endless


def quick_one_line(*args: str, within_s: float = 20.0, needle: str = "") -> str:
    """Run uwbloc in a subprocess (a hang is what is tested): exit 2, one line, soon."""
    t0 = time.monotonic()
    try:
        r = uwbloc(*args, timeout=within_s)
    except subprocess.TimeoutExpired:
        pytest.fail(f"uwbloc {' '.join(args)} still running after {within_s} s")
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert needle in lines[0], lines[0]
    assert time.monotonic() - t0 < within_s
    return lines[0]


def test_an_absurd_offset_is_refused_and_the_file_kept(anchors_file: Path) -> None:
    before = anchors_file.read_bytes()
    quick_one_line("anchors", "offset", str(anchors_file), "1.7e308", "0", "0", needle="1000 m")
    quick_one_line("anchors", "offset", str(anchors_file), "5000", "0", "0", needle="1000 m")
    assert anchors_file.read_bytes() == before
    load_anchors(anchors_file)


def test_a_tiny_offset_round_trips_through_the_file(capsys, anchors_file: Path) -> None:  # type: ignore[no-untyped-def]
    from uwbloc.cli.main import main
    assert main(["anchors", "offset", str(anchors_file), "0.00001", "0", "0"]) == 0
    assert main(["anchors", "show", str(anchors_file)]) == 0, capsys.readouterr().err
    assert load_anchors(anchors_file).position(1)[0] == pytest.approx(1e-5, abs=1e-12)
    assert yaml.safe_load(anchors_file.read_text())[1]["x"] == pytest.approx(1e-5)  # cfclient reads it too


def test_a_ranges_file_spanning_years_is_refused(tmp_path: Path, anchors_file: Path) -> None:
    ranges = tmp_path / "r.csv"
    ranges.write_text("t_ms,anchor_id,distance_m\n0,1,3.0\n1e10,1,3.0\n")  # two readings 116 days apart
    quick_one_line("replay", "--anchors", str(anchors_file), "--ranges", str(ranges), "--out",
                   str(tmp_path / "e.csv"), "--no-plots", needle="span")


@pytest.mark.parametrize("edit, needle", [
    (lambda d: d["host"].update(poll_period_ms=1e9), "poll_period_ms"),
    (lambda d: d["host"].update(request_timeout_ms=1e9), "request_timeout_ms"),
    (lambda d: d.update(duration_s=1e9), "duration_s"),
    (lambda d: d.update(duration_s=float("inf")), "duration_s"),
])
def test_absurd_scenario_times_are_refused(tmp_path: Path, edit, needle: str) -> None:  # type: ignore[no-untyped-def]
    d = default_mapping()
    edit(d)
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(d))
    quick_one_line("sim", "--scenario", str(tmp_path / "s.yaml"), "--duration", "5", "--quiet", needle=needle) \
        if needle != "duration_s" else \
        quick_one_line("sim", "--scenario", str(tmp_path / "s.yaml"), "--quiet", needle=needle)


@pytest.mark.parametrize("args", [
    ("sim", "--duration", "inf"), ("sim", "--duration", "nan"), ("sim", "--duration", "1e9"),
    ("run", "--uri", "sim://", "--duration", "inf"), ("run", "--uri", "sim://", "--duration", "-1"),
    ("bench", "--seconds", "inf"), ("bench", "--seconds", "nan"), ("bench", "--problems", "100000000000"),
    ("calibrate", "--sim", "--baud", "0"),
])
def test_absurd_arguments_are_usage_errors(args: tuple[str, ...]) -> None:
    quick_one_line(*args, needle="outside")


def test_a_huge_anchors_file_is_rejected_before_parsing(tmp_path: Path) -> None:
    big = tmp_path / "big.yaml"
    with big.open("w") as f:
        line = "# " + "x" * 1000 + "\n"
        for _ in range(50_000):  # 50 MB
            f.write(line)
    quick_one_line("anchors", "show", str(big), within_s=10, needle="too large")


def test_calibrate_has_an_overall_deadline_when_the_base_station_keeps_sending(capsys) -> None:  # type: ignore[no-untyped-def]
    with FakeBase(endless) as base:
        t0 = time.monotonic()
        line = one_line_error(capsys, "calibrate", "--port", base.path, "--ids", "1-4", "--rangings", "2",
                              "--timeout", "3", "--quiet")
    assert time.monotonic() - t0 < 10
    assert "3 s" in line and "--timeout" in line


def test_a_tdoa_log_spanning_years_or_before_the_clock_is_refused(tmp_path: Path) -> None:
    anchors = tmp_path / "a8.yaml"
    save_anchors(anchors, AnchorSet.from_mapping({1: (0, 0, 0.2), 2: (6, 0, 2.8), 3: (6, 6, 0.2), 4: (0, 6, 2.8)}))
    log = tmp_path / "tdoa.csv"
    base = ("replay", "--anchors", str(anchors), "--tdoa", str(log), "--out", str(tmp_path / "e.csv"), "--no-plots")
    log.write_text("t_ms,anchor_a,anchor_b,tdoa_m\n0,1,2,0.5\n1e10,1,2,0.5\n")
    quick_one_line(*base, needle="span")
    log.write_text("t_ms,anchor_a,anchor_b,tdoa_m\n-5,1,2,0.5\n10,1,2,0.5\n")
    quick_one_line(*base, needle="t_ms -5 is outside")


def test_a_usd_log_beyond_the_cap_is_refused_before_reading(tmp_path: Path) -> None:
    log = tmp_path / "log00"
    with log.open("wb") as f:  # sparse: nothing is written but the size
        f.truncate(MAX_USD_LOG_BYTES + 1)
    quick_one_line("import", "usd", str(log), "--out", str(tmp_path / "out"), within_s=10, needle="too large")
    assert not (tmp_path / "out").exists()
