"""`uwbloc run --uri udp://...` against `uwbloc sim --serve-udp`, through cflib's own UDP code
path, as a user runs them: two processes on loopback, and the simulator restarted mid-run."""
from __future__ import annotations

import json
import socket
import subprocess
import sys
import time
from pathlib import Path

from uwbloc.anchors import save_anchors
from uwbloc.scenario import load_scenario


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def serve(port: int, seconds: float) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", "uwbloc", "sim", "--scenario", "ideal", "--serve-udp", str(port),
                             "--duration", str(seconds), "--quiet"], text=True)


def test_daemon_polls_through_cflib_and_survives_a_simulator_restart(tmp_path: Path) -> None:
    port = free_port()
    anchors = tmp_path / "anchors.yaml"
    save_anchors(anchors, load_scenario(None).anchors)
    # The ideal room: the subject is the link through cflib and its restart. In the realistic room the
    # daemon, on the true anchors without a take-off pad, gets its first agreeing fix only once the
    # Crazyflie has climbed (~2.4 s), which on a loaded machine left too few poses before the restart.
    first = serve(port, 5.0)
    try:
        time.sleep(1.0)
        daemon = subprocess.Popen([sys.executable, "-m", "uwbloc", "run", "--uri", f"udp://127.0.0.1:{port}",
                                   "--anchors", str(anchors), "--duration", "10",
                                   "--poses", str(tmp_path / "poses.csv"), "--json", str(tmp_path / "m.json")],
                                  stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        first.wait(timeout=30)
        time.sleep(0.8)  # the simulator is gone for a while
        second = serve(port, 8.0)
        out, err = daemon.communicate(timeout=60)
        second.terminate()
        second.wait(timeout=30)
    finally:
        for p in (first,):
            if p.poll() is None:
                p.kill()
    assert daemon.returncode == 0, err
    assert "link lost" in err and "link restored" in err
    t = [float(line.split(",")[0]) for line in (tmp_path / "poses.csv").read_text().splitlines()[1:]]
    lost = max(range(1, len(t)), key=lambda i: t[i] - t[i - 1])  # the outage: the widest gap
    before, after = t[:lost], t[lost:]
    assert len(before) > 60 and len(after) > 60  # poses before the restart and again after it
    m = json.loads((tmp_path / "m.json").read_text())
    assert m["poses"] == len(t) and m["latency_ms"]["p50"] < 20
