"""The command line as a user meets it: help, the default scenario, and bad input of every
kind answered with one line on stderr and exit code 2, never a traceback."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from uwbloc.cli.main import main


def uwbloc(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "uwbloc", *args], capture_output=True, text=True, timeout=120)


def one_line_error(capsys, argv: list[str], *needles: str) -> str:  # type: ignore[no-untyped-def]
    code = main(argv)
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    lines = [line for line in err.splitlines() if not line.startswith("usage:")]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for n in needles:
        assert n in lines[0], lines[0]
    return lines[0]


def test_help_documents_every_command() -> None:
    r = uwbloc("--help")
    assert r.returncode == 0
    for cmd in ("sim", "replay", "run", "bench"):
        assert cmd in r.stdout
        sub = uwbloc(cmd, "--help")
        assert sub.returncode == 0 and "usage: uwbloc " + cmd in sub.stdout


def test_print_scenario_is_the_default_and_parses(tmp_path: Path) -> None:
    r = uwbloc("sim", "--print-scenario")
    assert r.returncode == 0
    data = yaml.safe_load(r.stdout)
    assert len(data["anchors"]) == 6 and data["trajectory"]["kind"] == "figure8" and data["duration_s"] == 30
    path = tmp_path / "s.yaml"
    path.write_text(r.stdout)
    json_path = tmp_path / "m.json"
    assert main(["sim", "--scenario", str(path), "--duration", "2", "--quiet", "--json", str(json_path)]) == 0
    m = json.loads(json_path.read_text())
    for key in ("rmse_m", "p95_m", "crlb_rmse_m", "update_rate_hz", "latency_ms", "anchors", "sim_speed_x"):
        assert key in m
    assert set(m["rmse_m"]) == {"x", "y", "z", "3d"} and set(m["latency_ms"]) == {"p50", "p99"}
    for a in m["anchors"].values():
        assert {"success_rate", "bad_readings", "corrected"} <= set(a)


def test_print_host_config_lists_the_filter_settings() -> None:
    r = uwbloc("sim", "--print-host-config")
    assert r.returncode == 0 and "host:" in r.stdout and "method:" in r.stdout


@pytest.mark.parametrize("edit, needle", [
    (lambda d: d.update(wind=3), "wind"),
    (lambda d: d["radio"].update(loss_prob=1.5), "radio.loss_prob"),
    (lambda d: d["radio"].update(range_noise_m="loud"), "radio.range_noise_m"),
    (lambda d: d["trajectory"].update(kind="spiral"), "trajectory.kind"),
    (lambda d: d["trajectory"].update(spede_mps=1), "spede_mps"),
    (lambda d: d["anchors"].pop(5) and d["anchors"].pop(6) and d["anchors"].pop(4), "4"),
    (lambda d: d["anchors"][2].update(x=float("nan")), "2"),
    (lambda d: d["radio"].update(anchor_failures=[{"id": 9, "from_s": 1, "to_s": 2}]), "anchor_failures"),
    (lambda d: d["host"].update(method="magic"), "host.method"),
    (lambda d: d.update(duration_s=-1), "duration_s"),
])
def test_bad_scenarios_name_the_key(capsys, tmp_path: Path, edit, needle: str) -> None:  # type: ignore[no-untyped-def]
    from uwbloc.scenario import default_mapping
    d = default_mapping()
    edit(d)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(d))
    one_line_error(capsys, ["sim", "--scenario", str(path), "--quiet"], needle)


def test_unreadable_inputs(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    one_line_error(capsys, ["sim", "--scenario", str(tmp_path / "missing.yaml")], "missing.yaml")
    (tmp_path / "broken.yaml").write_text("anchors: {1: [\n")
    one_line_error(capsys, ["sim", "--scenario", str(tmp_path / "broken.yaml")], "YAML")
    one_line_error(capsys, ["sim", "--duration", "0"], "--duration")


def test_bad_arguments_are_usage_errors() -> None:
    for args in (("sim", "--duration", "soon"), ("frobnicate",), ("replay", "--anchors", "a.yaml")):
        r = uwbloc(*args)
        assert r.returncode == 2 and "Traceback" not in r.stderr and "error" in r.stderr


def test_bad_replay_inputs(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    from uwbloc.anchors import save_anchors
    from uwbloc.scenario import load_scenario
    anchors = tmp_path / "anchors.yaml"
    save_anchors(anchors, load_scenario(None).anchors)
    ranges = tmp_path / "ranges.csv"
    base = ["replay", "--anchors", str(anchors), "--ranges", str(ranges), "--out", str(tmp_path / "e.csv"), "--quiet"]
    for text, needle in (("time,anchor,d\n1,1,2\n", "header"),
                         ("t_ms,anchor_id,distance_m\n1,1,far\n", "ranges.csv:2"),
                         ("t_ms,anchor_id,distance_m\n1,9,2.0\n", "anchor 9"),
                         ("t_ms,anchor_id,distance_m\n1,1,-2.0\n", "distance_m"),
                         ("", "empty")):
        ranges.write_text(text)
        one_line_error(capsys, base, needle)
    ranges.write_text("t_ms,anchor_id,distance_m\n0,1,2.0\n")
    (tmp_path / "anchors_bad.yaml").write_text("1: {x: 0, y: 0}\n")
    one_line_error(capsys, ["replay", "--anchors", str(tmp_path / "anchors_bad.yaml"), "--ranges", str(ranges),
                            "--out", str(tmp_path / "e.csv")], "anchors_bad.yaml")
    one_line_error(capsys, base[:-1] + ["--config", str(tmp_path / "nope.yaml")], "nope.yaml")


def test_run_needs_anchors_for_real_links(capsys) -> None:  # type: ignore[no-untyped-def]
    one_line_error(capsys, ["run", "--uri", "udp://127.0.0.1:1"], "--anchors")
    one_line_error(capsys, ["run", "--uri", "sim://elsewhere"], "sim://")


def test_run_against_the_simulated_crazyflie(tmp_path: Path) -> None:
    poses = tmp_path / "poses.csv"
    r = uwbloc("run", "--uri", "sim://", "--duration", "2", "--quiet", "--poses", str(poses))
    assert r.returncode == 0, r.stderr
    rows = poses.read_text().splitlines()
    # >= 50 poses/s in real time, from when the deck ranges: switched on, it first listens
    # whether the room runs time slots (docs/multi-tag.md)
    from uwbloc.protocol import MAX_SLOTS, PARAM_TDMA_SLOT_US
    listening_s = (MAX_SLOTS + 1) * PARAM_TDMA_SLOT_US * 1e-6
    assert rows[0].startswith("t_s,x_m,y_m,z_m") and len(rows) > 50 * (2 - listening_s)


def test_the_printed_scenario_names_every_key_a_scenario_takes() -> None:
    """`--print-scenario` documents every key: each settings dataclass's fields are in it."""
    import dataclasses

    import yaml

    from uwbloc.host_settings import HostKeys
    from uwbloc.scenario import default_text, load_scenario
    from uwbloc.sim.arena import TagFirmware
    from uwbloc.sim.attitude import AttitudeModel
    from uwbloc.sim.link import LinkModel
    from uwbloc.sim.medium import RadioModel
    from uwbloc.sim.phy import PhyMode
    from uwbloc.sim.trajectory import TrajectoryConfig

    r = uwbloc("sim", "--print-scenario")
    assert r.returncode == 0 and r.stdout == default_text()
    m = yaml.safe_load(r.stdout)
    sections = [(RadioModel, m["radio"]), (PhyMode, m["radio"]["phy"]), (TrajectoryConfig, m["trajectory"]),
                (AttitudeModel, m["crazyflie"]["attitude"]), (TagFirmware, m["crazyflie"]["firmware"]),
                (LinkModel, m["link"])]
    # The deck's timings default to the engine-parameter table (protocol/uwbloc.yaml): the
    # scenario names them in a comment rather than repeating the table's numbers.
    from_table = {TagFirmware: {"reply_timeout_us", "ranging_gap_us", "stale_us"}}
    for cls, section in sections:
        keys = {f.name for f in dataclasses.fields(cls) if f.init}
        assert keys - from_table.get(cls, set()) <= set(section), cls.__name__
    assert all(name in r.stdout for name in from_table[TagFirmware])
    host = {f.name for f in dataclasses.fields(HostKeys)} - {"onboard_threshold_mm", "onboard_rho_permille"}
    assert host <= set(m["host"])  # null (keep the deck's) is their default: not written out
    load_scenario(None)  # and it parses
