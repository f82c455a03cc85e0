"""Anchor ids as the Crazyflie numbers them, 0-255: a room numbered 0-5 (and one with anchor
255) flies in the simulator, is recorded, and replays through the deck's own table, as the
user runs them (`uwbloc sim`, `uwbloc replay`)."""
from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
import yaml

from uwbloc.anchors import load_anchors
from uwbloc.cli.main import main
from uwbloc.scenario import default_mapping


# The host told its radios are calibrated (no per-anchor bias states, which wander with the
# phase of the polls in this room, so that a replay could not match the live run), for both.
CALIBRATED_HOST = default_mapping("ideal")["host"] | {"ekf": {"anchor_bias_std_m": 0.0, "anchor_bias_drift_std_m": 0.0}}


def room(tmp_path: Path, ids: tuple[int, ...]) -> Path:
    """The ideal room (anchors 1-6) with its anchors renumbered to `ids` (in the realistic room
    each radio's errors are drawn for its address: renumbered, they are other devices)."""
    m = default_mapping("ideal")
    m["host"] = CALIBRATED_HOST
    old = sorted(m["anchors"])
    m["anchors"] = {new: m["anchors"][o] for new, o in zip(ids, old)}
    path = tmp_path / "room.yaml"
    path.write_text(yaml.safe_dump(m))
    return path


def _ids_in(path: Path) -> set[int]:
    with open(path, newline="") as f:
        return {int(row["anchor_id"]) for row in csv.DictReader(f)}


def _fly(tmp_path: Path, ids: tuple[int, ...], rec: Path | None = None) -> dict:
    js = tmp_path / f"sim{ids[0]}.json"
    out = ["--out", str(rec)] if rec is not None else []
    assert main(["sim", "--scenario", str(room(tmp_path, ids)), "--duration", "8", "--quiet", "--no-plots",
                 *out, "--json", str(js)]) == 0
    return json.loads(js.read_text())


@pytest.fixture(scope="module")
def numbered_from_one(tmp_path_factory) -> dict:  # type: ignore[no-untyped-def]
    return _fly(tmp_path_factory.mktemp("one"), (1, 2, 3, 4, 5, 6))


@pytest.mark.parametrize("ids", [(0, 1, 2, 3, 4, 5), (0, 7, 8, 100, 200, 255)])
def test_a_room_numbered_from_zero_flies_and_replays(tmp_path: Path, numbered_from_one: dict,
                                                     ids: tuple[int, ...]) -> None:
    rec = tmp_path / "rec"
    m = _fly(tmp_path, ids, rec)
    assert set(m["anchors"]) == {str(i) for i in ids}
    # ids are labels: the same room numbered differently is the same flight, anchor 0 included
    assert m["rmse_m"] == numbered_from_one["rmse_m"]
    one = list(numbered_from_one["anchors"].values())
    assert [a["rangings"] for a in m["anchors"].values()] == [a["rangings"] for a in one]
    assert m["rmse_m"]["3d"] < 0.15
    assert load_anchors(rec / "anchors.yaml").ids == ids
    assert _ids_in(rec / "ranges.csv") == set(ids)

    rj = tmp_path / "replay.json"
    host = tmp_path / "host.yaml"  # the live run's host settings
    host.write_text(yaml.safe_dump({"host": CALIBRATED_HOST}))
    assert main(["replay", "--anchors", str(rec / "anchors.yaml"), "--ranges", str(rec / "ranges.csv"),
                 "--truth", str(rec / "truth.csv"), "--out", str(tmp_path / "est.csv"), "--no-plots",
                 "--config", str(host), "--json", str(rj)]) == 0
    r = json.loads(rj.read_text())
    assert set(r["anchors"]) == {str(i) for i in ids} and r["anchors"][str(ids[0])]["rangings"] > 100
    assert r["rmse_m"]["3d"] == pytest.approx(m["rmse_m"]["3d"], rel=0.25)
