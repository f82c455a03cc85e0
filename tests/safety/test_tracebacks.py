"""Inputs that used to end in a traceback now end in one line and exit 2."""
from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from uwbloc.scenario import default_mapping

from .conftest import in_process, one_line_error

LATIN1 = "t_ms,anchor_id,distance_m\n0,1,3.0\n# caf\xe9\n".encode("latin-1")


def test_non_utf8_bytes_in_every_input(capsys, tmp_path: Path, anchors_file: Path, scenario_file: Path,
                                       recording: Path) -> None:  # type: ignore[no-untyped-def]
    bad = tmp_path / "bad.csv"
    bad.write_bytes(LATIN1)
    out = str(tmp_path / "e.csv")
    replay = ["replay", "--anchors", str(anchors_file), "--out", out, "--quiet", "--no-plots"]
    one_line_error(capsys, *replay, "--ranges", str(bad), needles=("UTF-8",))
    truth = tmp_path / "truth.csv"
    truth.write_bytes(b"t_ms,x_m,y_m,z_m\n0,1,1,1\n\xff\xfe,1,1,1\n")
    one_line_error(capsys, *replay, "--ranges", str(recording / "ranges.csv"), "--truth", str(truth),
                   needles=("UTF-8",))
    scenario_file.write_bytes(scenario_file.read_bytes() + b"\n# \xe9t\xe9\n")
    one_line_error(capsys, "sim", "--scenario", str(scenario_file), needles=("UTF-8",))
    config = tmp_path / "host.yaml"
    config.write_bytes(b"host: {method: ekf}  # \xe9\n")
    one_line_error(capsys, "sim", "--config", str(config), needles=("UTF-8",))
    rec = tmp_path / "rec"
    shutil.copytree(recording, rec)
    with (rec / "poses.csv").open("ab") as f:
        f.write(b"\xc3\x28,1,2\n")
    one_line_error(capsys, "plot", str(rec), "--out", str(tmp_path / "fig"), needles=("UTF-8",))


def test_negative_t_ms_in_ranges(capsys, tmp_path: Path, anchors_file: Path) -> None:  # type: ignore[no-untyped-def]
    ranges = tmp_path / "r.csv"
    ranges.write_text("t_ms,anchor_id,distance_m\n-5,1,3.0\n10,2,3.0\n")
    one_line_error(capsys, "replay", "--anchors", str(anchors_file), "--ranges", str(ranges), "--out",
                   str(tmp_path / "e.csv"), "--no-plots", needles=("t_ms",))


@pytest.mark.parametrize("edit, needle", [
    (lambda d: d.update(trajectory={"kind": "waypoints", "points": [[1, 1, 1], [1, 1, 1]]}), "points[1]"),
    (lambda d: d.update(trajectory={"kind": "waypoints", "points": [[1, 1, 1], [1, 1, 1], [2, 2, 1]]}), "points[1]"),
])
def test_scenarios_that_used_to_crash(capsys, tmp_path: Path, edit, needle: str) -> None:  # type: ignore[no-untyped-def]
    d = default_mapping()
    edit(d)
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(d))
    one_line_error(capsys, "sim", "--scenario", str(tmp_path / "s.yaml"), "--duration", "1", "--quiet",
                   needles=(needle,))


def test_a_host_section_that_is_a_list(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    (tmp_path / "h.yaml").write_text("host: [1, 2]\n")
    one_line_error(capsys, "sim", "--config", str(tmp_path / "h.yaml"), "--duration", "1", needles=("host",))


def test_a_full_standard_output_is_one_line() -> None:
    with open("/dev/full", "w") as full:
        r = subprocess.run([sys.executable, "-m", "uwbloc", "sim", "--print-scenario"], stdout=full,
                           stderr=subprocess.PIPE, text=True, timeout=60)
    assert r.returncode == 2 and r.stderr.strip().count("\n") == 0 and "Traceback" not in r.stderr, r.stderr
    assert "cannot write the output (No space left on device)" in r.stderr


def test_poses_to_a_full_device_is_one_line(tmp_path: Path) -> None:
    r = subprocess.run([sys.executable, "-m", "uwbloc", "run", "--uri", "sim://?fast", "--duration", "5", "--quiet",
                        "--poses", "/dev/full"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert r.stderr.strip().splitlines()[-1].startswith("uwbloc run: error: ") and "/dev/full" in r.stderr


def test_plot_into_an_existing_file(capsys, tmp_path: Path, recording: Path) -> None:  # type: ignore[no-untyped-def]
    f = tmp_path / "figs"
    f.write_text("not a folder")
    one_line_error(capsys, "plot", str(recording), "--out", str(f), needles=("is a file",))
    assert f.read_text() == "not a folder"


def test_a_utf8_bom_in_a_csv_is_accepted(capsys, tmp_path: Path, anchors_file: Path, recording: Path) -> None:  # type: ignore[no-untyped-def]
    ranges = tmp_path / "bom.csv"
    ranges.write_bytes(b"\xef\xbb\xbf" + (recording / "ranges.csv").read_bytes())
    code, _, err = in_process(capsys, "replay", "--anchors", str(anchors_file), "--ranges", str(ranges), "--out",
                              str(tmp_path / "e.csv"), "--quiet", "--no-plots")
    assert code == 0, err
