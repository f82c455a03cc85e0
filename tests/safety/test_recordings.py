"""A recording loses at most the last second, whatever ends the run."""
from __future__ import annotations

import json
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import yaml

from uwbloc.recording import CsvSink
from uwbloc.scenario import default_mapping


def test_a_row_reaches_the_disk_within_a_second_without_further_rows(tmp_path: Path) -> None:
    sink = CsvSink(tmp_path / "events.csv", ("t_ms", "message"))
    sink.row(("1.0", "anchor 3 dead"))
    time.sleep(1.6)  # silence: no later row pushes this one out
    assert "anchor 3 dead" in (tmp_path / "events.csv").read_text()
    sink.close()


def _wait_for(path: Path, rows: int, within_s: float = 60.0) -> None:
    deadline = time.monotonic() + within_s
    while time.monotonic() < deadline:
        if path.exists() and path.read_text().count("\n") > rows:
            return
        time.sleep(0.2)
    raise AssertionError(f"{path}: fewer than {rows} rows after {within_s} s")


def _daemon(tmp_path: Path, *extra: str) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", "uwbloc", "run", *extra], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=tmp_path)


def test_sigterm_ends_a_run_like_ctrl_c_with_summary_json_and_metrics(tmp_path: Path) -> None:
    p = _daemon(tmp_path, "--uri", "sim://", "--duration", "60", "--quiet", "--out", "rec", "--json", "m.json")
    _wait_for(tmp_path / "rec" / "poses.csv", rows=100)  # running (a loaded machine starts slowly)
    p.send_signal(signal.SIGTERM)
    out, err = p.communicate(timeout=30)
    assert p.returncode == 143 and "Traceback" not in err, err
    assert err.strip() == "uwbloc run: terminated"
    assert "uwbloc run: sim://" in out                                   # the summary
    m = json.loads((tmp_path / "m.json").read_text())
    assert m["poses"] > 50
    assert json.loads((tmp_path / "rec" / "metrics.json").read_text())["poses"] == m["poses"]


def test_events_before_a_kill_9_are_on_disk(tmp_path: Path) -> None:
    """Two anchors die together; the process is killed (no clean-up at all) seconds later."""
    sc = default_mapping("ideal")  # a fix from the first second; the subject is the events on disk
    sc["radio"]["anchor_failures"] = [{"id": 2, "from_s": 1.0, "to_s": 1000.0},
                                      {"id": 5, "from_s": 1.0, "to_s": 1000.0}]
    (tmp_path / "room.yaml").write_text(yaml.safe_dump(sc))
    p = _daemon(tmp_path, "--uri", "sim://", "--scenario", "room.yaml", "--duration", "60", "--quiet", "--out", "rec")
    events = tmp_path / "rec" / "events.csv"
    try:
        _wait_for(tmp_path / "rec" / "poses.csv", rows=250)  # about 4 s of flight: both judged dead by 2 s
        time.sleep(2.5)                                      # then silence: no further event comes
    finally:
        p.kill()
        p.communicate(timeout=30)
    rows = events.read_text().splitlines()[1:]
    dead = sorted(int(r.split(",")[1]) for r in rows if ",dead," in r)
    assert dead == [2, 5], rows


def test_run_out_writes_metrics_json(tmp_path: Path) -> None:
    r = subprocess.run([sys.executable, "-m", "uwbloc", "run", "--uri", "sim://", "--scenario", "ideal",
                        "--duration", "2", "--quiet", "--out", str(tmp_path / "rec")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "rec" / "metrics.json").read_text())["poses"] > 50


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_a_run_whose_link_gives_up_still_writes_its_json_and_summary(tmp_path: Path, anchors_file: Path) -> None:
    port = _free_udp_port()  # nothing listens there
    t0 = time.monotonic()
    r = subprocess.run([sys.executable, "-m", "uwbloc", "run", "--uri", f"udp://127.0.0.1:{port}", "--anchors",
                        str(anchors_file), "--duration", "3", "--json", str(tmp_path / "m.json")],
                       capture_output=True, text=True, timeout=25)
    assert time.monotonic() - t0 < 15                                   # --duration holds while reconnecting
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert "uwbloc run: udp://" in r.stdout                              # the summary
    assert r.stderr.strip().splitlines()[-1].startswith("uwbloc run: error: ")
    assert json.loads((tmp_path / "m.json").read_text())["poses"] == 0
