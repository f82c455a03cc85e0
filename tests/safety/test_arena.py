"""The data-safety guarantees for the simulated arena of several Crazyflies (`tags:`): `sim --out`
writes a recording of recordings (a folder per Crazyflie) that --force replaces whole, every
Crazyflie's files are flushed on the timer, and each Crazyflie's host side runs in constant
memory, as the single one does."""
from __future__ import annotations

import copy
import random
import time
from pathlib import Path
from typing import Any

import pytest
import yaml

from uwbloc.scenario import default_mapping, parse_scenario
from uwbloc.sim.airtime import AirtimeMeter
from uwbloc.sim_session import SimSession

from .conftest import in_process, one_line_error, two_crazyflies


def files_of(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


def scenario_file(tmp_path: Path, name: str, data: dict[str, Any]) -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data))
    return p


def test_sim_out_over_an_arena_and_back_needs_force_and_leaves_no_stale_file(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    three = copy.deepcopy(default_mapping("classroom")) | {"duration_s": 1.0}
    three["tags"] = three["tags"][:3]
    for tag in three["tags"]:
        tag["start_s"] = 0.0
    three_yaml, two_yaml = scenario_file(tmp_path, "three.yaml", three), scenario_file(tmp_path, "two.yaml",
                                                                                       two_crazyflies())
    sim = ["sim", "--quiet", "--no-plots"]
    fresh: dict[str, set[str]] = {}
    for label, extra in (("two", ["--scenario", str(two_yaml)]), ("one", ["--duration", "1"])):
        code, _, err = in_process(capsys, *sim, *extra, "--out", str(tmp_path / f"fresh_{label}"))
        assert code == 0, err
        fresh[label] = files_of(tmp_path / f"fresh_{label}")
    assert {"cf1/ranges.csv", "cf2/metrics.json", "airtime.csv", "meta.json", "metrics.json"} <= fresh["two"]

    rec = tmp_path / "rec"
    code, _, err = in_process(capsys, *sim, "--scenario", str(three_yaml), "--out", str(rec))
    assert code == 0, err
    for figure in ("index.html", "arena_paths.png", "airtime.png", "cf1/index.html", "cf3/trajectory.png"):
        (rec / figure).write_text("an old figure")
    before = {name: (rec / name).read_bytes() for name in files_of(rec) if (rec / name).is_file()}
    one_line_error(capsys, *sim, "--scenario", str(two_yaml), "--out", str(rec), needles=("--force",))
    assert {name: (rec / name).read_bytes() for name in before} == before    # refused: untouched

    # two Crazyflies over three: cf3's folder and every old figure go; the user's own file stays
    (rec / "notes.txt").write_text("mine")
    code, _, err = in_process(capsys, *sim, "--scenario", str(two_yaml), "--out", str(rec), "--force")
    assert code == 0, err
    assert files_of(rec) == fresh["two"] | {"notes.txt"}
    # one Crazyflie over the arena: no Crazyflie's folder left
    code, _, err = in_process(capsys, *sim, "--duration", "1", "--out", str(rec), "--force")
    assert code == 0, err
    assert files_of(rec) == fresh["one"] | {"notes.txt"}
    # and the arena again over the single recording
    code, _, err = in_process(capsys, *sim, "--scenario", str(two_yaml), "--out", str(rec), "--force")
    assert code == 0, err
    assert files_of(rec) == fresh["two"] | {"notes.txt"}
    assert not [p for p in rec.rglob(".*")]  # no temporary file left by the atomic writes

    # a folder of the user's where a Crazyflie's recording would go: refused before anything goes
    (rec / "cf2" / "ranges.csv").unlink()
    (rec / "cf2" / "meta.json").unlink()
    (rec / "cf2" / "photo.jpg").write_text("x")
    kept = files_of(rec)
    one_line_error(capsys, *sim, "--scenario", str(two_yaml), "--out", str(rec), "--force",
                   needles=("cf2 holds files that are not a recording",))
    assert files_of(rec) == kept


def test_every_crazyflies_files_reach_the_disk_within_a_second(tmp_path: Path) -> None:
    """Rows written, then a silence (the progress callback sleeps): the timer flushes them, for
    every Crazyflie's folder, although no buffer filled and no file was closed."""
    session = SimSession(parse_scenario(two_crazyflies(duration_s=3.0), "two"), out=tmp_path / "rec")
    seen: dict[str, float] = {}

    def progress(t: float, _total: float) -> None:
        if seen or t < 1.0:
            return
        time.sleep(1.6)
        for name in ("cf1", "cf2"):
            rows = (tmp_path / "rec" / name / "ranges.csv").read_text().splitlines()
            seen[name] = float(rows[-1].split(",")[0]) / 1000 if len(rows) > 1 else 0.0
        seen["t"] = t

    session.run(progress)
    assert seen["cf1"] > seen["t"] - 0.1 and seen["cf2"] > seen["t"] - 0.1, seen


def test_each_crazyflie_of_an_arena_runs_in_constant_memory(monkeypatch: pytest.MonkeyPatch) -> None:
    import uwbloc.sim_session as sim_session

    monkeypatch.setattr(sim_session, "DEFAULT_CAPACITY", 64)  # a small bound, reached in seconds
    session = SimSession(parse_scenario(two_crazyflies(duration_s=5.0), "two"))
    m = session.run()
    for run in session.runs:
        assert len(run.record.t) <= 64 and run.record.seen > 250   # poses kept evenly, not all of them
        assert run.cf.rangings == []                              # summed as they came, never listed
        t = m["tags"][run.name]
        assert t["rangings"] > 500 and 0 < t["good_rangings"] <= t["rangings"]
        assert t["rmse_m"]["3d"] < 0.3 and t["anchors"]["1"]["std_m"] is not None
    assert len(m["airtime"]["per_second"]) == 5 and m["airtime"]["frames"] == m["frames"]["on_air"] > 1000
    assert session.arena.medium.airtime is None                   # the flight's frames only


def _reference_busy(frames: list[tuple[float, float]], t_end: float) -> tuple[list[float], float]:
    """Busy time per second and in all: every frame merged with the ones it overlaps."""
    bins = [0.0] * int(t_end)
    total = 0.0
    merged: list[list[float]] = []
    for a, b in sorted(f for f in frames if f[0] < t_end):
        if merged and a <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    for a, b in merged:
        b = min(b, t_end)
        total += b - a
        for k in range(int(a), min(int(b) + 1, len(bins))):
            bins[k] += max(0.0, min(b, k + 1) - max(a, k))
    return bins, total


def test_the_airtime_meter_sums_frames_out_of_order_in_constant_memory() -> None:
    rng = random.Random(4)
    meter = AirtimeMeter(until=20.0)
    frames, held, now = [], 0, 0.0
    while now < 20.5:  # frames leave in the order the nodes decide, each a little after "now"
        now += rng.expovariate(3000.0)
        start = now + rng.uniform(10e-6, 400e-6)
        end = start + rng.uniform(100e-6, 600e-6)
        frames.append((start, end))
        meter.add(start, end, now)
        held = max(held, len(meter._held))
    air = meter.result()
    bins, total = _reference_busy(frames, 20.0)
    assert held <= 80                                           # a few frames in flight, not the flight
    assert air.frames == sum(f[0] < 20.0 for f in frames) > 50_000
    assert air.per_second == pytest.approx(bins, abs=1e-9) and air.overall == pytest.approx(total / 20.0)
