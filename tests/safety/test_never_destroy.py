"""uwbloc never overwrites what the user gave it, and every file it writes
for the user appears whole or not at all."""
from __future__ import annotations

import os
import resource
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from uwbloc.anchors import AnchorFileError, AnchorSet, load_anchors, save_anchors
from uwbloc.range_bias import AnchorBias, RangeBiasModel

from ..importers.usd_encoder import log_from_recording
from .conftest import in_process, one_line_error


def snapshot(*paths: Path) -> dict[Path, bytes]:
    return {p: p.read_bytes() for p in paths}


def test_replay_outputs_that_are_its_inputs_are_refused(capsys, monkeypatch, tmp_path: Path, anchors_file: Path,
                                                        recording: Path) -> None:  # type: ignore[no-untyped-def]
    ranges = tmp_path / "ranges.csv"
    ranges.write_bytes((recording / "ranges.csv").read_bytes())
    truth = tmp_path / "truth.csv"
    truth.write_bytes((recording / "truth.csv").read_bytes())
    before = snapshot(ranges, truth, anchors_file)
    base = ["replay", "--anchors", str(anchors_file), "--ranges", str(ranges), "--truth", str(truth), "--quiet",
            "--no-plots"]
    for out in (ranges, truth, anchors_file):
        one_line_error(capsys, *base, "--out", str(out), needles=("refusing to overwrite",))
    one_line_error(capsys, *base, "--out", str(tmp_path / "e.csv"), "--json", str(ranges), needles=("--ranges",))
    # the same file by another name: a relative path, and a symlink
    monkeypatch.chdir(tmp_path)
    one_line_error(capsys, *base, "--out", "./ranges.csv", needles=("--ranges",))
    (tmp_path / "link.csv").symlink_to(ranges)
    one_line_error(capsys, *base, "--out", "link.csv", needles=("--ranges",))
    assert snapshot(ranges, truth, anchors_file) == before


def test_sim_run_calibrate_outputs_that_are_inputs_are_refused(capsys, tmp_path: Path, anchors_file: Path,
                                                               scenario_file: Path) -> None:  # type: ignore[no-untyped-def]
    before = snapshot(anchors_file, scenario_file)
    one_line_error(capsys, "sim", "--scenario", str(scenario_file), "--json", str(scenario_file), "--duration", "1",
                   needles=("--scenario",))
    one_line_error(capsys, "run", "--uri", "sim://", "--anchors", str(anchors_file), "--poses", str(anchors_file),
                   "--duration", "1", needles=("--anchors",))
    one_line_error(capsys, "calibrate", "--sim", "--scenario", str(scenario_file), "--out", str(scenario_file),
                   needles=("--scenario",))
    out = tmp_path / "new.yaml"
    one_line_error(capsys, "calibrate", "--sim", "--out", str(out), "--json", str(out), needles=("same file",))
    (tmp_path / "j.json").symlink_to(out)
    one_line_error(capsys, "calibrate", "--sim", "--out", str(out), "--json", str(tmp_path / "j.json"),
                   needles=("same file",))
    assert snapshot(anchors_file, scenario_file) == before and not out.exists()


def test_tune_and_anchors_outputs_that_are_inputs_are_refused(capsys, tmp_path: Path, recording: Path,
                                                              anchors_file: Path) -> None:  # type: ignore[no-untyped-def]
    config = tmp_path / "host.yaml"
    config.write_text("host: {method: ekf}\n")
    before = snapshot(config, recording / "ranges.csv")
    one_line_error(capsys, "tune", str(recording), "--config", str(config), "--write", str(config), "--no-plots",
                   needles=("--config",))
    one_line_error(capsys, "tune", str(recording), "--write", str(recording / "ranges.csv"), "--no-plots",
                   needles=("ranges.csv",))
    assert snapshot(config, recording / "ranges.csv") == before


def test_sim_out_into_a_recording_needs_force_and_leaves_no_stale_file(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    rec = tmp_path / "rec"
    code, _, err = in_process(capsys, "sim", "--duration", "2", "--out", str(rec), "--quiet")
    assert code == 0, err
    assert (rec / "trajectory.png").exists()
    meta = (rec / "meta.json").read_bytes()
    one_line_error(capsys, "sim", "--duration", "2", "--seed", "5", "--out", str(rec), "--quiet",
                   needles=("--force",))
    assert (rec / "meta.json").read_bytes() == meta          # refused: the old recording untouched
    (rec / "notes.txt").write_text("mine")
    code, _, err = in_process(capsys, "sim", "--duration", "2", "--seed", "5", "--out", str(rec), "--quiet",
                              "--no-plots", "--force")
    assert code == 0, err
    assert not (rec / "trajectory.png").exists() and not (rec / "index.html").exists()  # no stale figures
    assert (rec / "notes.txt").read_text() == "mine"          # not ours: kept
    other = tmp_path / "other"
    other.mkdir()
    (other / "thesis.tex").write_text("x")
    one_line_error(capsys, "sim", "--duration", "1", "--out", str(other), "--force", "--quiet",
                   needles=("holds no recording",))


def _limited(limit_bytes: int) -> None:
    """In the child: files may not grow beyond limit_bytes (a disk that fills up)."""
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))


def test_a_full_disk_leaves_the_anchors_file_whole(tmp_path: Path, anchors_file: Path) -> None:
    before = anchors_file.read_bytes()
    r = subprocess.run([sys.executable, "-m", "uwbloc", "anchors", "offset", str(anchors_file), "0.5", "0", "0"],
                       capture_output=True, text=True, timeout=60, preexec_fn=lambda: _limited(64))
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert anchors_file.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temporary file left


@pytest.mark.parametrize("argv", [
    ["sim", "--duration", "1", "--quiet", "--json", "{out}"],
    ["replay", "--anchors", "{anchors}", "--ranges", "{ranges}", "--out", "{out}", "--quiet", "--no-plots"],
])
def test_a_full_disk_is_one_line_and_keeps_the_old_output(tmp_path: Path, anchors_file: Path, recording: Path,
                                                          argv: list[str]) -> None:
    out = tmp_path / "out.txt"
    out.write_text("the previous result\n")
    args = [a.format(out=out, anchors=anchors_file, ranges=recording / "ranges.csv") for a in argv]
    r = subprocess.run([sys.executable, "-m", "uwbloc", *args], capture_output=True, text=True, timeout=120,
                       preexec_fn=lambda: _limited(1000))
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert out.read_text() == "the previous result\n"


def test_devices_are_written_in_place_never_replaced(capsys, anchors_file: Path, recording: Path) -> None:  # type: ignore[no-untyped-def]
    import stat
    code, _, err = in_process(capsys, "replay", "--anchors", str(anchors_file),
                              "--ranges", str(recording / "ranges.csv"), "--out", "/dev/null", "--json", "/dev/null",
                              "--quiet", "--no-plots")
    assert code == 0, err
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    assert not [p for p in os.listdir("/dev") if p.startswith(".null.")]


def test_import_usd_never_writes_into_a_recording(capsys, tmp_path: Path, recording: Path) -> None:  # type: ignore[no-untyped-def]
    rec = tmp_path / "rec"
    shutil.copytree(recording, rec)
    log = tmp_path / "log00"
    log.write_bytes(log_from_recording(rec))
    before = {p.name: p.read_bytes() for p in rec.iterdir()}
    one_line_error(capsys, "import", "usd", str(log), "--out", str(rec), needles=("holds a uwbloc recording",))
    assert {p.name: p.read_bytes() for p in rec.iterdir()} == before


def test_an_anchors_file_the_reader_would_refuse_is_never_written(tmp_path: Path) -> None:
    """calibrate bias on a short session could fit a term no anchor has and write a file that
    `load_anchors` then refused; the check now comes before the file is touched."""
    rows = {1: (0.0, 0.0, 0.2), 2: (0.0, 6.0, 0.2), 3: (6.0, 0.0, 0.2), 4: (3.0, 3.0, 2.9)}
    plain = AnchorSet.from_mapping(rows)
    path = tmp_path / "a.yaml"
    save_anchors(path, plain)
    before = path.read_bytes()
    wild = RangeBiasModel.from_terms({1: AnchorBias(sin_el_m=18.0, elevation_deg=(8.0, 10.0))}, rows)
    with pytest.raises(AnchorFileError, match=r"\(not written\).*sin_el_m"):
        save_anchors(path, AnchorSet(plain.ids, plain.positions, wild))
    assert path.read_bytes() == before and load_anchors(path) == plain
