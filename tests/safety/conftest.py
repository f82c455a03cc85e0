"""Shared inputs for the data-safety tests: an anchors file, the default scenario as a file, a
short simulated recording, an arena's recording of two Crazyflies, and a runner for the command
line in-process and in a subprocess."""
from __future__ import annotations

import copy
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml

from uwbloc.anchors import save_anchors
from uwbloc.cli.main import main
from uwbloc.scenario import default_mapping, default_text, load_scenario


def uwbloc(*args: str, timeout: float = 60, **kw: object) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "uwbloc", *args], capture_output=True, text=True,
                          timeout=timeout, **kw)  # type: ignore[call-overload]


def in_process(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def one_line_error(capsys: pytest.CaptureFixture[str], *argv: str, needles: tuple[str, ...] = ()) -> str:
    code, _, err = in_process(capsys, *argv)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, (code, err)
    for n in needles:
        assert n in lines[0], lines[0]
    return lines[0]


@pytest.fixture()
def anchors_file(tmp_path: Path) -> Path:
    p = tmp_path / "anchors.yaml"
    save_anchors(p, load_scenario(None).anchors)
    return p


@pytest.fixture()
def scenario_file(tmp_path: Path) -> Path:
    p = tmp_path / "scenario.yaml"
    p.write_text(default_text())
    return p


@pytest.fixture(scope="session")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 2 s simulated recording, made once (treat it as read-only)."""
    d = tmp_path_factory.mktemp("rec") / "rec"
    # the ideal room: poses from the first second (the realistic one's first fix without the pad
    # comes after ~2.4 s, the Crazyflie on the ground behind its own body)
    assert main(["sim", "--scenario", "ideal", "--duration", "2", "--out", str(d), "--quiet", "--no-plots"]) == 0
    return d


def two_crazyflies(duration_s: float = 1.0) -> dict[str, Any]:
    """The classroom's first two Crazyflies, in two slots, switched on 0.1 s apart."""
    data = copy.deepcopy(default_mapping("classroom"))
    data["duration_s"] = duration_s
    data["tags"] = data["tags"][:2]
    data["tags"][1]["start_s"] = 0.1
    data["host"]["slots"] = 2
    return data


@pytest.fixture(scope="session")
def arena_recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 1 s simulated arena of two Crazyflies (a folder each), made once (treat it as read-only)."""
    d = tmp_path_factory.mktemp("arena")
    (d / "two.yaml").write_text(yaml.safe_dump(two_crazyflies()))
    assert main(["sim", "--scenario", str(d / "two.yaml"), "--out", str(d / "arena"), "--quiet", "--no-plots"]) == 0
    return d / "arena"
