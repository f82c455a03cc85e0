"""Link trouble prints one line per distinct problem, counted, and --duration
holds while the daemon reconnects."""
from __future__ import annotations

import json
import random
import threading
import time
from pathlib import Path

from uwbloc.cli.main import main
from uwbloc.scenario import load_scenario
from uwbloc.sim.arena import Arena
from uwbloc.sim.crtp_arena import serve_arena

from .conftest import uwbloc


def test_an_unresolvable_host_is_a_few_lines_and_ends_with_the_duration(tmp_path: Path, anchors_file: Path) -> None:
    t0 = time.monotonic()
    r = uwbloc("run", "--uri", "udp://nonexistent.invalid:19850", "--anchors", str(anchors_file), "--duration", "3",
               "--json", str(tmp_path / "m.json"), timeout=25)
    assert time.monotonic() - t0 < 15
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert len(lines) <= 4, r.stderr
    assert "not found" in lines[-1] and lines[-1].startswith("uwbloc run: error: ")
    problems = json.loads((tmp_path / "m.json").read_text())["link_problems"]
    assert sum(problems.values()) >= 2  # every failed attempt counted, though said once


def test_spoofed_datagrams_at_the_client_are_counted_not_printed(capfd, tmp_path: Path, anchors_file: Path) -> None:  # type: ignore[no-untyped-def]
    """Garbage that seems to come from the simulator's own address (the client's socket accepts
    nothing else): cflib's handlers choke on it and log each with a traceback."""
    server = serve_arena(Arena(load_scenario("ideal").arena), 0)
    server.start()
    stop = threading.Event()
    sent = [0]

    def spoof() -> None:
        rng = random.Random(1)
        while not stop.is_set():
            time.sleep(0.002)
            for addr in list(server._clients):
                for _ in range(5):
                    server._sock.sendto(bytes(rng.randrange(256) for _ in range(rng.randrange(1, 32))), addr)  # type: ignore[union-attr]
                    sent[0] += 1

    spoofer = threading.Thread(target=spoof, daemon=True)
    spoofer.start()
    try:
        code = main(["run", "--uri", server.uri, "--anchors", str(anchors_file), "--duration", "4",
                     "--json", str(tmp_path / "m.json")])
    finally:
        stop.set()
        spoofer.join(timeout=5)
        server.stop()
    err = capfd.readouterr().err
    assert code == 0, err
    assert sent[0] > 1000
    assert "Traceback" not in err
    problem_lines = [ln for ln in err.splitlines() if ln.startswith("cflib:") or ln.startswith("link problems")]
    assert 1 <= len(problem_lines) <= 5, err
    m = json.loads((tmp_path / "m.json").read_text())
    assert sum(m["link_problems"].values()) > 100 and m["poses"] > 100


def test_a_link_still_down_when_the_run_ends_is_said_and_the_run_ends_on_time(capfd, tmp_path: Path,
                                                                                anchors_file: Path) -> None:  # type: ignore[no-untyped-def]
    server = serve_arena(Arena(load_scenario("ideal").arena), 0)
    server.start()
    stopper = threading.Timer(2.0, server.stop)  # the simulator goes away for good, mid-run
    stopper.start()
    t0 = time.monotonic()
    try:
        code = main(["run", "--uri", server.uri, "--anchors", str(anchors_file), "--duration", "5", "--quiet",
                     "--json", str(tmp_path / "m.json")])
    finally:
        stopper.cancel()
        server.stop()
    err = capfd.readouterr().err
    assert code == 0 and time.monotonic() - t0 < 12, err      # ended as asked, not 30 s of retries later
    assert "before the end of the run and not restored" in err and "Traceback" not in err
    assert json.loads((tmp_path / "m.json").read_text())["poses"] > 30
