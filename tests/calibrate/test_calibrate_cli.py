"""`uwbloc calibrate` and `uwbloc anchors` as a user meets them, the acceptance criteria
included: the simulated room calibrated within 5 cm RMS in under 10 s of simulated time, an
anchor switched off named and the rest solved, and a flight on the calibrated file as accurate
as on the true positions (within 20 %)."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from uwbloc.anchors import load_anchors
from uwbloc.cli.main import main
from uwbloc.scenario import default_mapping


def run(capsys, argv: list[str]) -> tuple[int, str, str]:  # type: ignore[no-untyped-def]
    try:
        code = main(argv)
    except SystemExit as e:  # argparse's own errors
        code = int(e.code or 0)
    out = capsys.readouterr()
    return code, out.out, out.err


def one_line_error(capsys, argv: list[str], *needles: str) -> str:  # type: ignore[no-untyped-def]
    code, _, err = run(capsys, argv)
    lines = [ln for ln in err.strip().splitlines() if not ln.startswith("usage:")]
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, err
    for n in needles:
        assert n in lines[0], lines[0]
    return lines[0]


def scenario(tmp_path: Path, **radio: Any) -> Path:
    m = default_mapping("ideal")
    m["radio"].update(radio)
    path = tmp_path / "room.yaml"
    path.write_text(yaml.safe_dump(m))
    return path


def test_simulated_room_within_5cm_in_under_10s(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    out, js = tmp_path / "anchors.yaml", tmp_path / "cal.json"
    code, stdout, err = run(capsys, ["calibrate", "--sim", "--scenario", "ideal", "--rangings", "20", "--out", str(out),
                                     "--json", str(js)])
    assert code == 0, err
    d = json.loads(js.read_text())
    assert d["truth"]["rms_m"] < 0.05                     # the default room: range noise 5 cm
    assert d["sim_time_s"] < 10.0
    assert d["run"]["readings"] > 0.9 * d["run"]["expected"] and d["run"]["missing"] == []
    assert set(d["anchors"]) == {"1", "2", "3", "4", "5", "6"}
    assert all(p["spread_m"] > 0.02 for p in d["pairs"].values())  # the spread per pair is reported
    anchors = load_anchors(out)
    assert anchors.ids == (1, 2, 3, 4, 5, 6)
    np.testing.assert_allclose(anchors.position(1), 0.0)
    assert "anchor 1: ranged 2, 3, 4, 5, 6" in err           # progress of the ranging phase, on stderr
    assert "resid cm" in stdout and "moved cm" in stdout and "against the simulated room" in stdout


def numbered_from_zero(tmp_path: Path) -> Path:
    """The ideal room with its anchors numbered 0-5, as the Crazyflie numbers them."""
    m = default_mapping("ideal")
    m["anchors"] = {i: m["anchors"][i + 1] for i in range(6)}
    path = tmp_path / "room0.yaml"
    path.write_text(yaml.safe_dump(m))
    return path


@pytest.mark.parametrize("first", [0, 1])
def test_the_reference_frame_is_the_three_lowest_ids(capsys, tmp_path: Path, first: int) -> None:
    """Anchor 0 is an ordinary anchor: a room numbered from 0 calibrates as well as one from 1,
    on the three lowest ids (docs/calibration.md)."""
    room = ["--scenario", str(numbered_from_zero(tmp_path)) if first == 0 else "ideal"]
    out, js = tmp_path / "anchors.yaml", tmp_path / "cal.json"
    code, stdout, err = run(capsys, ["calibrate", "--sim", *room, "--rangings", "10", "--quiet", "--out", str(out),
                                     "--json", str(js)])
    assert code == 0, err
    d = json.loads(js.read_text())
    ids = tuple(range(first, first + 6))
    assert d["references"] == list(ids[:3]) and d["run"]["missing"] == []
    assert set(d["anchors"]) == {str(i) for i in ids} and d["truth"]["rms_m"] < 0.05
    anchors = load_anchors(out)
    assert anchors.ids == ids
    np.testing.assert_allclose(anchors.position(first), 0.0)  # the lowest id is the origin
    assert abs(anchors.position(first + 1)[2]) < 1e-9 and anchors.position(first + 1)[1] > 0  # the next: xy-plane
    assert anchors.position(first + 2)[1:] == pytest.approx([0.0, 0.0])  # the third: on +x


def test_port_mode_against_a_serial_device(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    """--port with the simulated base station behind a pseudo-terminal: the hardware code path."""
    from uwbloc.scenario import load_scenario
    from uwbloc.sim.serial_link import SimSerialPort

    out = tmp_path / "anchors.yaml"
    with SimSerialPort(load_scenario("ideal").arena) as sim:
        code, stdout, err = run(capsys, ["calibrate", "--port", sim.path, "--ids", "1-6", "--rangings", "10",
                                         "--above", "5,6", "--out", str(out)])
    assert code == 0, err
    assert "anchors 5, 6 above the reference plane" in stdout and "against the simulated room" not in stdout
    assert load_anchors(out).position(5)[2] > 2.0


def test_an_anchor_switched_off_is_named_and_the_rest_solved(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    sc = scenario(tmp_path, anchor_failures=[{"id": 5, "from_s": 0.0, "to_s": 1000.0}])
    js = tmp_path / "cal.json"
    code, stdout, err = run(capsys, ["calibrate", "--sim", "--scenario", str(sc), "--quiet", "--json", str(js)])
    assert code == 0, err
    d = json.loads(js.read_text())
    assert d["run"]["missing"] == [5] and "5" in d["not_located"] and set(d["anchors"]) == {"1", "2", "3", "4", "6"}
    assert d["truth"]["rms_m"] < 0.05
    assert "anchors that did not take part: 5" in stdout


def test_flying_on_the_calibrated_file(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    cal = tmp_path / "anchors.yaml"
    # the reference anchors stand 20 cm high in the default room: the offset puts the floor at 0
    code, _, err = run(capsys, ["calibrate", "--sim", "--quiet", "--offset", "0", "0", "0.2", "--out", str(cal)])
    assert code == 0, err
    rmse = {}
    for name, extra in (("true", []), ("calibrated", ["--anchors", str(cal)])):
        js = tmp_path / f"{name}.json"
        code, _, err = run(capsys, ["sim", "--duration", "10", "--quiet", "--json", str(js), *extra])
        assert code == 0, err
        rmse[name] = json.loads(js.read_text())["rmse_m"]["3d"]
    assert rmse["calibrated"] < 1.2 * rmse["true"], rmse


def ten_anchor_room(tmp_path: Path) -> Path:
    """The default room with four more anchors at mid heights and offsets of +-15 cm: enough
    pairs for per-anchor antenna-delay offsets."""
    m = default_mapping("ideal")
    m["anchors"].update({7: {"x": 0.1, "y": 3.0, "z": 2.0}, 8: {"x": 5.9, "y": 3.0, "z": 1.2},
                         9: {"x": 3.0, "y": 0.1, "z": 1.6}, 10: {"x": 3.0, "y": 5.9, "z": 0.8}})
    m["radio"]["antenna_delay_spread_ticks"] = 30.0
    sc = tmp_path / "ten.yaml"
    sc.write_text(yaml.safe_dump(m))
    return sc


def test_offsets_reach_the_host_settings(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    sc = ten_anchor_room(tmp_path)
    host, js = tmp_path / "host.yaml", tmp_path / "cal.json"
    code, _, err = run(capsys, ["calibrate", "--sim", "--scenario", str(sc), "--seed", "3", "--quiet",
                                "--host-config", str(host), "--json", str(js)])
    assert code == 0, err
    d = json.loads(js.read_text())
    assert d["delays"]["applied"] == "per-anchor"
    truth = d["truth"]["offsets_true_m"]
    assert np.std(list(truth.values())) > 0.05             # 30 ticks: offsets of +-10 cm and more
    assert d["truth"]["offsets_error_rms_m"] < 0.04
    written = yaml.safe_load(host.read_text())["host"]["anchor_offsets_m"]
    assert set(written) == set(range(1, 11))
    code, _, err = run(capsys, ["sim", "--scenario", str(sc), "--seed", "3", "--duration", "2", "--quiet",
                                "--config", str(host)])
    assert code == 0, err                                  # the pipeline takes the file as it is


@pytest.mark.parametrize("argv, needle", [
    (["calibrate", "--port", "/dev/ttyNONE7"], "/dev/ttyNONE7: cannot open the serial port"),
    (["calibrate", "--sim", "--rangings", "0"], "--rangings must be in 1-255"),
    (["calibrate", "--sim", "--ids", "250-256"], "--ids: anchor ids are 0-255"),
    (["calibrate", "--sim", "--ids", "0-16"], "--ids: 17 anchors, one run handles at most 16"),
    (["calibrate", "--sim", "--ids", "one"], "is not a list of anchor ids"),
    (["calibrate", "--port", "/dev/x", "--scenario", "a.yaml"], "go with --sim"),
    (["calibrate", "--sim", "--reference", "1,2"], "--reference: three different anchor ids"),
    (["calibrate", "--sim", "--scenario", "/nonexistent.yaml"], "cannot read the scenario"),
    (["calibrate", "--sim", "--pair-timeout-ms", "0"], "--pair-timeout-ms must be in 1-65535"),
    (["calibrate", "--sim", "--mirror", "--above", "5"], "not allowed with argument"),
    (["calibrate"], "one of the arguments --port --sim is required"),
    (["calibrate", "--sim", "--offset", "0", "0", "nan"], "--offset: DX DY DZ must be finite"),
    (["anchors", "offset", "x.yaml", "1", "2"], "the following arguments are required: DZ"),
    (["anchors"], "the following arguments are required: VERB"),
])
def test_bad_input_is_one_line(capsys, argv: list[str], needle: str) -> None:  # type: ignore[no-untyped-def]
    one_line_error(capsys, argv, needle)


def test_too_few_anchors_left_is_an_error_after_the_report(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    code, stdout, err = run(capsys, ["calibrate", "--sim", "--quiet", "--ids", "1-3"])
    assert code == 2 and "only 3 anchors located: a flight needs 4" in err
    assert "anchor      x m" in stdout                    # the table was still printed


def test_anchors_show_offset_mirror(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    f = tmp_path / "a.yaml"
    f.write_text("1: {x: 0.0, y: 0.0, z: 0.0}\n2: {x: 0.0, y: 6.0, z: 0.0}\n3: {x: 6.0, y: 0.0, z: 0.0}\n"
                 "4: {x: 2.0, y: 3.0, z: -2.5}\n")
    code, out, _ = run(capsys, ["anchors", "show", str(f)])
    assert code == 0 and "4 anchors" in out and "-2.500" in out and "span 3-D" in out
    moved = tmp_path / "b.yaml"
    code, out, _ = run(capsys, ["anchors", "offset", str(f), "1", "-2", "0.25", "--out", str(moved)])
    assert code == 0
    np.testing.assert_allclose(load_anchors(moved).position(4), [3.0, 1.0, -2.25])
    np.testing.assert_allclose(load_anchors(f).position(4), [2.0, 3.0, -2.5])  # --out leaves FILE alone
    code, out, _ = run(capsys, ["anchors", "mirror", str(moved)])
    assert code == 0 and "mirrored" in out
    np.testing.assert_allclose(load_anchors(moved).position(4), [3.0, 1.0, 2.25])
    run(capsys, ["anchors", "mirror", str(moved)])
    np.testing.assert_allclose(load_anchors(moved).position(4), [3.0, 1.0, -2.25])
    flat = tmp_path / "flat.yaml"
    flat.write_text("1: {x: 0, y: 0, z: 1}\n2: {x: 0, y: 6, z: 1}\n3: {x: 6, y: 0, z: 1}\n4: {x: 6, y: 6, z: 1}\n")
    code, out, _ = run(capsys, ["anchors", "show", str(flat)])
    assert code == 0 and "coplanar" in out


@pytest.mark.parametrize("text, needle", [
    (None, "cannot read anchors file"),
    ("1: {x: 0, y: 0}\n", "missing coordinate z"),
    ("[1, 2]\n", "expected a mapping"),
])
def test_anchors_bad_files_are_one_line(capsys, tmp_path: Path, text: str | None, needle: str) -> None:  # type: ignore[no-untyped-def]
    f = tmp_path / "bad.yaml"
    if text is not None:
        f.write_text(text)
    for verb in (["show"], ["mirror"], ["offset"]):
        argv = ["anchors", *verb, str(f)] + (["0", "0", "1"] if verb == ["offset"] else [])
        one_line_error(capsys, argv, needle)
