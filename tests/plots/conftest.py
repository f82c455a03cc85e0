"""One short simulated recording for every test here, made once per session: the default
arena for 4 s, with anchor 4 switched off for a second so one anchor clearly has the most bad
readings. `no_truth_recording` is the same folder as a real flight leaves it: truth.csv with
its header only and no ranges.csv."""
from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import pytest

from uwbloc.recording import COLUMNS
from uwbloc.scenario import load_scenario
from uwbloc.sim.arena import AnchorFailure
from uwbloc.sim_session import SimSession

WORST_ANCHOR = 4


@pytest.fixture(scope="session")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    sc = load_scenario(None)
    arena = dataclasses.replace(sc.arena, anchor_failures=(AnchorFailure(WORST_ANCHOR, 1.0, 2.0),))
    out = tmp_path_factory.mktemp("plots") / "short_flight"
    SimSession(dataclasses.replace(sc, arena=arena, duration_s=4.0), out=out).run()
    return out


@pytest.fixture(scope="session")
def no_truth_recording(recording: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("plots") / "real_flight"
    shutil.copytree(recording, out, ignore=shutil.ignore_patterns("*.png", "*.html", "ranges.csv", "truth.csv"))
    (out / "truth.csv").write_text(",".join(COLUMNS["truth.csv"]) + "\n")
    return out
