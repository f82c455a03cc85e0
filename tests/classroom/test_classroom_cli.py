"""The classroom's commands as a user meets them: the one-command demo end to end, and bad input
answered with one line on stderr and exit code 2."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from uwbloc.cli.main import main

pytestmark = pytest.mark.timeout(180)


def one_line_error(capsys, argv: list[str], *needles: str) -> str:  # type: ignore[no-untyped-def]
    code = main(argv)
    err = capsys.readouterr().err.strip()
    lines = [line for line in err.splitlines() if not line.startswith("usage:")]
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, err
    for n in needles:
        assert n in lines[0], lines[0]
    return lines[0]


@pytest.mark.slow
def test_the_one_command_demo(tmp_path: Path) -> None:
    out = tmp_path / "classroom.json"
    r = subprocess.run([sys.executable, "-m", "uwbloc", "classroom", "--sim", "2", "--duration", "4",
                        "--http", "127.0.0.1:0", "--json", str(out), "--quiet"],
                       capture_output=True, text=True, timeout=150)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "own copy of the room" in r.stdout           # the output says each flies in its own arena
    assert "dashboard: http://127.0.0.1:" in r.stdout and "#token=" in r.stdout
    f = json.loads(out.read_text())
    assert set(f["students"]) == {"cf1", "cf2"} and f["poses_lost"] == 0
    for d in f["delivery"].values():
        assert d["published"] > 0 and d["lost"] == 0, f["delivery"]
    assert f["dashboard"]["updates_per_s"] > 15
    assert 0 < f["teacher_cpu_core_share"] < 1


def test_bad_input(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    one_line_error(capsys, ["classroom", "--sim", "0"], "--sim: 0 is outside 1-32")
    one_line_error(capsys, ["classroom", "--sim", "2", "--http", "nowhere"], "HOST:PORT")
    one_line_error(capsys, ["classroom", "--sim", "2", "--duration", "-1"], "--duration")
    one_line_error(capsys, ["classroom", "--sim", "2", "--anchor-off", "3:20"], "ID:FROM:TO")
    one_line_error(capsys, ["classroom", "--sim", "2", "--anchor-off", "3:30:20"], "ID:FROM:TO")
    one_line_error(capsys, ["classroom", "--sim", "2", "--anchor-off", "200:1:2"], "not 200")
    key = tmp_path / "cf1.key"
    key.write_text("secret\n")
    os.chmod(key, 0o600)
    one_line_error(capsys, ["student", "--cf", "cf 1", "--teacher", "tcp/127.0.0.1:7447", "--key", str(key)], "name")
    one_line_error(capsys, ["student", "--cf", "cf1", "--teacher", "127.0.0.1:7447", "--key", str(key)], "endpoint")
    one_line_error(capsys, ["student", "--cf", "cf1", "--key", str(key)], "--teacher")
    one_line_error(capsys, ["student", "--cf", "cf1", "--teacher", "tcp/127.0.0.1:7447", "--key",
                            str(tmp_path / "none.key")], "cannot read")
    os.chmod(key, 0o644)
    one_line_error(capsys, ["student", "--cf", "cf1", "--teacher", "tcp/127.0.0.1:7447", "--key", str(key)],
                   "chmod 600")
    os.chmod(key, 0o600)
    one_line_error(capsys, ["student", "--cf", "cf1", "--teacher", "tcp/127.0.0.1:7447", "--key", str(key),
                            "--uri", "radio://0/80/2M/XYZ"], "radio address")
    one_line_error(capsys, ["student", "--cf", "cf1", "--teacher", "tcp/127.0.0.1:7447", "--key", str(key),
                            "--scenario", "x.yaml"], "--uri sim://")
    state = str(tmp_path / "teacher")
    one_line_error(capsys, ["teacher", "--state", state, "--http", "x"], "HOST:PORT")
    one_line_error(capsys, ["teacher", "--state", state, "--listen", "tcp/1.2.3.4"], "endpoint")
    one_line_error(capsys, ["teacher", "--state", state, "--mocap", "kinect:1.2.3.4"], "not one of")
    one_line_error(capsys, ["teacher", "--state", state, "--mocap", "vicon"], "TYPE:HOST")
    one_line_error(capsys, ["teacher", "--state", state, "--register", "cf1=udp://x:1"], "NAME=radio://")
    one_line_error(capsys, ["teacher", "--state", state, "--anchors", str(tmp_path / "missing.yaml")], "missing.yaml")
    (tmp_path / "reg.yaml").write_text("crazyflies: {E7: {}}\n")
    one_line_error(capsys, ["teacher", "--state", state, "--registry", str(tmp_path / "reg.yaml")], "radio address")


def test_the_teacher_command_starts_prints_the_token_once_and_stops(tmp_path: Path) -> None:
    state = tmp_path / "teacher"
    base = [sys.executable, "-m", "uwbloc", "teacher", "--state", str(state), "--listen", "tcp/127.0.0.1:0",
            "--http", "127.0.0.1:0", "--duration", "1", "--mocap", "mock:cf1(1,2,0.5,1,0,0,0)", "--quiet"]
    first = subprocess.run(base + ["--register", "cf1=radio://0/80/2M/E7E7E7E701"], capture_output=True, text=True,
                           timeout=60)
    assert first.returncode == 0, first.stderr
    token = (state / "token").read_text().strip()
    assert "teacher token (shown once" in first.stdout and token in first.stdout
    assert (state / "token").stat().st_mode & 0o777 == 0o600
    assert (state / "stations" / "cf1.key").exists()
    second = subprocess.run(base, capture_output=True, text=True, timeout=60)
    assert second.returncode == 0, second.stderr
    assert token not in second.stdout and "the teacher token is in" in second.stdout


STATION_RUN = """
import json, sys
from uwbloc.cli.main import main
code = main(sys.argv[1:])
print(json.dumps({"code": code, "sim": sorted(m for m in sys.modules if m.split(".")[:2] in (
    ["uwbloc", "sim"], ["uwbloc", "scenario"], ["uwbloc", "sim_session"], ["uwbloc", "classroom_sim"]))}))
"""


def test_a_station_on_a_radio_link_loads_no_simulator_module(tmp_path: Path) -> None:
    from .conftest import ROOM_FILE, make_teacher

    teacher = make_teacher(tmp_path).start()
    try:
        teacher.load_anchor_text(ROOM_FILE, "room.yaml")
        key = tmp_path / "cf1.key"
        key.write_text(teacher.secrets.station_keys["cf1"] + "\n")
        os.chmod(key, 0o600)
        summary = tmp_path / "cf1.json"
        # No Crazyradio here: the station gets its anchors, starts the pipeline, fails to open
        # the link (and says so), and stops after its duration.
        proc = subprocess.run([sys.executable, "-c", STATION_RUN, "student", "--cf", "cf1", "--key", str(key),
                               "--teacher", teacher.config.listen[0], "--uri", "radio://0/80/2M/E7E7E7E701",
                               "--duration", "3", "--quiet", "--json", str(summary)],
                              capture_output=True, text=True, timeout=60)
    finally:
        teacher.stop()
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    assert result["code"] == 0, proc.stderr
    assert result["sim"] == []
    messages = " ".join(json.loads(summary.read_text())["messages"])
    assert "radio://0/80/2M/E7E7E7E701: starting on 6 anchors" in messages, messages
