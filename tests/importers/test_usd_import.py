"""`uwbloc import usd` as a user meets it: the files it writes from each event type, its report,
logs cut short or damaged, bad arguments, and a simulated flight that replays the same after a
trip through a uSD-card log."""
from __future__ import annotations

import csv
import json
import math
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from uwbloc.cli.main import main
from uwbloc.importers.usd_files import quaternion_rpy_deg, tables
from uwbloc.importers.usdlog import decode

from .usd_encoder import (EST_ACCELERATION, EST_DISTANCE, EST_GYROSCOPE, EST_POSE, EST_POSITION, EST_TDOA,
                          EST_TOF, LogWriter, float32, log_from_recording, quaternion_from_rpy_deg)


def read(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def header(path: Path) -> list[str]:
    return path.read_text().splitlines()[0].split(",")


def flight_log() -> bytes:
    """A short real-looking log: TWR ranges to anchors 0-3 (the Crazyflie numbers from 0), TDoA,
    the motion-capture pose, the IMU and a time-of-flight sensor nobody imports."""
    w = LogWriter([EST_DISTANCE, EST_TDOA, EST_POSE, EST_ACCELERATION, EST_GYROSCOPE, EST_TOF])
    t = 2_000_000
    for k in range(40):
        w.event(EST_DISTANCE, t, k % 4, 1.0 + 0.01 * k)
        w.event(EST_TDOA, t + 100, k % 4, (k + 1) % 4, 0.25)
        w.event(EST_ACCELERATION, t + 500, 0.0, 0.0, 1.0)
        w.event(EST_GYROSCOPE, t + 503, 1.0, 2.0, 3.0)
        if k % 2 == 0:
            w.event(EST_POSE, t + 900, 1.0, 2.0, 0.5 + 0.01 * k, *quaternion_from_rpy_deg(10.0, -20.0, 30.0))
        w.event(EST_TOF, t + 950, 500)
        t += 10_000
    return w.finish()


def run_import(capsys: pytest.CaptureFixture[str], log: Path, out: Path) -> tuple[int, str]:
    code = main(["import", "usd", str(log), "--out", str(out)])
    return code, capsys.readouterr().err


def one_line_error(capsys: pytest.CaptureFixture[str], argv: list[str], *needles: str) -> str:
    try:
        code = main(argv)
    except SystemExit as e:   # argparse's own errors
        code = int(e.code or 0)
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    lines = [line for line in err.splitlines() if not line.startswith("usage:") and line.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    for n in needles:
        assert n in lines[0], lines[0]
    return lines[0]


def test_every_event_type_becomes_its_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = tmp_path / "log00"
    log.write_bytes(flight_log())
    code, err = run_import(capsys, log, tmp_path / "out")
    assert code == 0, err
    out = tmp_path / "out"
    assert header(out / "ranges.csv") == ["t_ms", "anchor_id", "distance_m"]
    ranges = read(out / "ranges.csv")
    assert len(ranges) == 40 and ranges[0] == {"t_ms": "2000.000", "anchor_id": "0", "distance_m": "1.000000"}
    assert {r["anchor_id"] for r in ranges} == {"0", "1", "2", "3"}          # ids as logged, 0 included
    assert float(ranges[7]["distance_m"]) == pytest.approx(float32(1.07), abs=1e-6)
    tdoa = read(out / "tdoa.csv")
    assert header(out / "tdoa.csv") == ["t_ms", "anchor_a", "anchor_b", "tdoa_m"]
    assert tdoa[1] == {"t_ms": "2010.100", "anchor_a": "1", "anchor_b": "2", "tdoa_m": "0.250000"}
    truth = read(out / "truth.csv")
    assert header(out / "truth.csv") == ["t_ms", "x_m", "y_m", "z_m", "roll_deg", "pitch_deg", "yaw_deg"]
    assert len(truth) == 20 and truth[0]["t_ms"] == "2000.900" and truth[1]["z_m"] == "0.520000"
    assert [float(truth[0][c]) for c in ("roll_deg", "pitch_deg", "yaw_deg")] == pytest.approx([10, -20, 30], abs=1e-3)
    imu = read(out / "imu.csv")
    assert len(imu) == 80
    assert imu[0] == {"t_ms": "2000.500", "acc_x_g": "0.000000", "acc_y_g": "0.000000", "acc_z_g": "1.000000",
                      "gyro_x_dps": "", "gyro_y_dps": "", "gyro_z_dps": ""}
    assert imu[1]["gyro_z_dps"] == "3.0000" and imu[1]["acc_z_g"] == ""
    # the report: types, counts, time span, what was written and what was not imported
    assert "CRC-32 matches" in err and "format version 2" in err
    assert "estDistance" in err and " 40 " in err and "estTOF" in err and "(not imported)" in err
    assert "time span 2000.000 - 2390.950 ms" in err and "(0.391 s)" in err
    for name, rows in (("ranges.csv", 40), ("tdoa.csv", 40), ("truth.csv", 20), ("imu.csv", 80)):
        assert f"wrote {out / name}: {rows} rows" in err
    assert not list(out.glob(".*")), "temporary files left behind"
    (tmp_path / "plain").write_text("")
    assert (out / "ranges.csv").stat().st_mode == (tmp_path / "plain").stat().st_mode  # the umask's mode


def test_a_log_without_some_events_skips_their_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    w = LogWriter([EST_DISTANCE, EST_TDOA])
    w.event(EST_DISTANCE, 10, 1, 2.0)
    log = tmp_path / "log01"
    log.write_bytes(w.finish())
    out = tmp_path / "out"
    out.mkdir()
    (out / "truth.csv").write_text("t_ms,x_m,y_m,z_m\n")       # from an earlier import
    code, err = run_import(capsys, log, out)
    assert code == 0
    assert "skipped tdoa.csv: no estTDOA events" in err
    assert "skipped truth.csv: the log has no estPose event type (the older truth.csv there is left as it was)" in err
    assert "skipped imu.csv:" in err
    assert sorted(p.name for p in out.iterdir()) == ["ranges.csv", "truth.csv"]
    assert (out / "truth.csv").read_text() == "t_ms,x_m,y_m,z_m\n"


def test_truth_from_positions_only_and_unusable_rows() -> None:
    w = LogWriter([EST_POSITION, EST_DISTANCE])
    w.event(EST_POSITION, 1000, 0, 1.0, 2.0, 3.0)        # location service (cflib send_extpos)
    w.event(EST_POSITION, 2000, 1, 9.0, 9.0, 9.0)        # lighthouse: not motion capture
    w.event(EST_POSITION, 3000, 0, math.nan, 2.0, 3.0)
    w.event(EST_DISTANCE, 1000, 1, -0.2)                 # replay's format holds 0-65.535 m
    w.event(EST_DISTANCE, 2000, 1, math.inf)
    w.event(EST_DISTANCE, 3000, 1, 70.0)
    w.event(EST_DISTANCE, 4000, 2, 0.0)                  # 0 stays: ranges.csv's "failed ranging"
    out = {t.name: t for t in tables(decode(w.finish()))}
    truth = out["truth.csv"]
    assert truth.sources == ("estPosition",) and [cells for _, cells in truth.rows] == ["1.000000,2.000000,3.000000,,,"]
    assert sum(truth.dropped.values()) == 2
    ranges = out["ranges.csv"]
    assert [cells for _, cells in ranges.rows] == ["2,0.000000"]
    assert ranges.dropped == {"distance outside 0-65.535 m": 3}


def test_quaternions_become_the_truth_files_angles() -> None:
    for rpy in [(0, 0, 0), (10, -20, 30), (-170, 45, 179), (5, 89.9, -90), (0, 0, -179.5)]:
        got = quaternion_rpy_deg(*quaternion_from_rpy_deg(*rpy))
        assert got is not None and got == pytest.approx(rpy, abs=1e-6)
    q = quaternion_from_rpy_deg(10, 20, 30)
    assert quaternion_rpy_deg(*(2 * c for c in q)) == pytest.approx((10, 20, 30))  # not normalized: fine
    assert quaternion_rpy_deg(0, 0, 0, 0) is None                                  # no quaternion was sent
    # yaw 90: the body's x axis points along +y; pitch 30 tilts the nose down (thrust towards +x)
    x, y, z, w = quaternion_from_rpy_deg(0, 30, 90)
    nose = (1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y))
    assert nose == pytest.approx((0, math.cos(math.radians(30)), -math.sin(math.radians(30))), abs=1e-9)


def test_a_cut_log_keeps_its_events_and_says_where_it_stopped(tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    data = flight_log()
    log = tmp_path / "log02"
    log.write_bytes(data[:-37])
    code, err = run_import(capsys, log, tmp_path / "out")
    assert code == 0
    # the CRC and the last estTOF event (12 bytes) are gone, and all but 1 byte of the estGyroscope before it
    assert f"stopped at byte {len(data) - 38} of {len(data) - 37} after 218 events" in err
    assert "the file ends 1 byte after the last whole event (cut short, no CRC-32)" in err
    assert "CRC-32 does not match" in err
    assert len(read(tmp_path / "out" / "ranges.csv")) == 40


def test_nothing_readable_is_one_line_and_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cases = {"empty": (b"", "empty file"), "text": (b"t_ms,anchor_id\n", "not a uSD-card event log"),
             "header": (flight_log()[:30], "the header is cut"),
             "no-events": (LogWriter([EST_DISTANCE]).finish(), "no event could be read")}
    for name, (data, needle) in cases.items():
        path = tmp_path / name
        path.write_bytes(data)
        one_line_error(capsys, ["import", "usd", str(path), "--out", str(tmp_path / "out")], needle, name)
    assert not (tmp_path / "out").exists()


def test_bad_arguments_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = tmp_path / "log00"
    log.write_bytes(flight_log())
    one_line_error(capsys, ["import", "usd", str(tmp_path / "missing"), "--out", str(tmp_path)], "missing")
    one_line_error(capsys, ["import", "usd", str(tmp_path), "--out", str(tmp_path / "o")], str(tmp_path))
    one_line_error(capsys, ["import", "usd", str(log)], "--out")
    one_line_error(capsys, ["import", "csv", str(log), "--out", str(tmp_path)], "csv")
    one_line_error(capsys, ["import", "usd", str(log), "--out", str(log)], "is a file")
    # a log saved as ranges.csv inside the output folder is never written over
    inside = tmp_path / "out" / "ranges.csv"
    inside.parent.mkdir()
    inside.write_bytes(flight_log())
    one_line_error(capsys, ["import", "usd", str(inside), "--out", str(inside.parent)], "is the input LOG")
    assert inside.read_bytes() == flight_log() and sorted(p.name for p in inside.parent.iterdir()) == ["ranges.csv"]


def test_reimport_replaces_whole_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "ranges.csv").write_text("old\n" * 1000)
    log = tmp_path / "log00"
    log.write_bytes(flight_log())
    assert run_import(capsys, log, out)[0] == 0
    assert len(read(out / "ranges.csv")) == 40
    assert sorted(p.name for p in out.iterdir()) == ["imu.csv", "ranges.csv", "tdoa.csv", "truth.csv"]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cut=st.integers(0, 4600), flips=st.lists(st.integers(0, 8 * 4600), max_size=3))
def test_damaged_logs_through_the_command_never_raise(capsys: pytest.CaptureFixture[str], cut: int,
                                                      flips: list[int]) -> None:
    data = bytearray(flight_log()[:cut])
    for bit in flips:
        if bit // 8 < len(data):
            data[bit // 8] ^= 1 << (bit % 8)
    with tempfile.TemporaryDirectory() as d:
        log = Path(d) / "log00"
        log.write_bytes(bytes(data))
        code = main(["import", "usd", str(log), "--out", str(Path(d) / "out")])
        err = capsys.readouterr().err
        assert code in (0, 2) and "Traceback" not in err
        if code == 2:
            assert len(err.strip().splitlines()) == 1, err
        else:
            assert (Path(d) / "out").is_dir()


def _replay(rec: Path, ranges: Path, truth: Path, name: str) -> dict:
    est, metrics = rec.parent / f"{name}.csv", rec.parent / f"{name}.json"
    assert main(["replay", "--anchors", str(rec / "anchors.yaml"), "--ranges", str(ranges), "--truth", str(truth),
                 "--out", str(est), "--json", str(metrics), "--no-plots", "--quiet"]) == 0
    return json.loads(metrics.read_text())


@pytest.mark.slow
def test_a_simulated_flight_replays_the_same_after_a_usd_log(tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    rec = tmp_path / "rec"
    assert main(["sim", "--duration", "8", "--seed", "3", "--out", str(rec), "--no-plots", "--quiet"]) == 0
    original = _replay(rec, rec / "ranges.csv", rec / "truth.csv", "original")
    log = tmp_path / "log00"
    log.write_bytes(log_from_recording(rec))
    code, err = run_import(capsys, log, tmp_path / "imported")
    assert code == 0, err
    imp = tmp_path / "imported"
    imported = _replay(rec, imp / "ranges.csv", imp / "truth.csv", "imported")
    # the same ranges to the millimetre, so the same estimates; truth differs by float32 rounding
    assert (tmp_path / "imported.csv").read_text() == (tmp_path / "original.csv").read_text()
    assert imported["poses"] == original["poses"]
    for axis in ("x", "y", "z", "3d"):
        assert imported["rmse_m"][axis] == pytest.approx(original["rmse_m"][axis], abs=2e-6)
    for a, b in zip(read(rec / "truth.csv"), read(imp / "truth.csv")):
        assert float(a["t_ms"]) == pytest.approx(float(b["t_ms"]), abs=5e-4)
        for c in ("x_m", "y_m", "z_m"):
            assert float(a[c]) == pytest.approx(float(b[c]), abs=1e-6)
        for c in ("roll_deg", "pitch_deg", "yaw_deg"):
            assert float(a[c]) == pytest.approx(float(b[c]), abs=2e-4)
    # as the stock firmware logs it: failed rangings leave no event; the table holds the last good value
    log.write_bytes(log_from_recording(rec, drop_failed=True))
    assert run_import(capsys, log, tmp_path / "firmware")[0] == 0
    fw = tmp_path / "firmware"
    firmware = _replay(rec, fw / "ranges.csv", fw / "truth.csv", "firmware")
    assert firmware["rmse_m"]["3d"] == pytest.approx(original["rmse_m"]["3d"], rel=0.15)
