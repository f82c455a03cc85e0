"""Say so instead of guessing: inputs that are ambiguous or contradict each other are refused, and
what goes wrong is named for what it is."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from uwbloc.scenario import default_mapping, default_text

from .conftest import in_process, one_line_error


def test_a_duplicate_anchor_id_in_a_scenario_is_refused(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    text = default_text().replace("anchors:\n", "anchors:\n  3: {x: 1.0, y: 1.0, z: 1.0}\n", 1)
    (tmp_path / "s.yaml").write_text(text)
    one_line_error(capsys, "sim", "--scenario", str(tmp_path / "s.yaml"), needles=("duplicate key 3",))


@pytest.mark.parametrize("name, text, argv", [
    ("host.yaml", "host:\n  method: ekf\n  method: seed\n", ["sim", "--duration", "1", "--config", "{f}"]),
    ("s.yaml", None, ["sim", "--scenario", "{f}"]),
    ("a.yaml", "1: {x: 0, y: 0, z: 0, x: 1}\n", ["anchors", "show", "{f}"]),
])
def test_duplicate_keys_are_refused_in_every_yaml(capsys, tmp_path: Path, name: str, text: str | None,
                                                  argv: list[str]) -> None:  # type: ignore[no-untyped-def]
    f = tmp_path / name
    twice = default_text().replace("duration_s: 30.0\n", "duration_s: 30.0\nduration_s: 5.0\n")
    f.write_text(text if text is not None else twice)
    one_line_error(capsys, *[a.format(f=f) for a in argv], needles=("duplicate key",))


def test_truth_without_time_in_common_is_an_error(capsys, tmp_path: Path, anchors_file: Path,
                                                  recording: Path) -> None:  # type: ignore[no-untyped-def]
    truth = tmp_path / "truth.csv"
    truth.write_text("t_ms,x_m,y_m,z_m\n9000000,1,1,1\n9000100,1,1,1\n")
    one_line_error(capsys, "replay", "--anchors", str(anchors_file), "--ranges", str(recording / "ranges.csv"),
                   "--truth", str(truth), "--out", str(tmp_path / "e.csv"), "--no-plots",
                   needles=("no time in common",))


@pytest.mark.parametrize("extra", [["--out", "rec"], ["--json", "m.json"], ["--anchors", "a.yaml"]])
def test_serve_udp_refuses_the_clients_options(capsys, extra: list[str]) -> None:  # type: ignore[no-untyped-def]
    one_line_error(capsys, "sim", "--serve-udp", "19999", "--duration", "1", *extra, needles=(extra[0],))


def test_a_bad_radio_key_is_named_once(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    d = default_mapping()
    d["radio"]["bogus"] = 1
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(d))
    line = one_line_error(capsys, "sim", "--scenario", str(tmp_path / "s.yaml"), needles=("radio.bogus",))
    assert "radio.phy" not in line


def test_a_far_away_anchor_is_named_not_called_collinear(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    f = tmp_path / "a.yaml"
    f.write_text("1: {x: 0, y: 0, z: 0.2}\n2: {x: 0, y: 2, z: 0.2}\n3: {x: 2, y: 0, z: 0.2}\n"
                 "4: {x: 2, y: 2, z: 0.2}\n5: {x: 1, y: 1, z: 1.2}\n6: {x: 999, y: 3, z: 0.9}\n")
    code, out, _ = in_process(capsys, "anchors", "show", str(f))
    assert code == 0
    geometry = [ln for ln in out.splitlines() if ln.startswith("geometry:")][0]
    assert "anchor 6" in geometry and "typo" in geometry
    assert "collinear" not in geometry and "coplanar" not in geometry


def test_event_lines_count_from_the_start_as_status_lines_do(tmp_path: Path) -> None:
    sc = default_mapping()
    sc["radio"]["anchor_failures"] = [{"id": 2, "from_s": 0.5, "to_s": 1000.0}]
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(sc))
    r = subprocess.run([sys.executable, "-m", "uwbloc", "run", "--uri", "sim://", "--scenario",
                        str(tmp_path / "s.yaml"), "--duration", "3"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    times = [float(t) for t in re.findall(r"^t=\s*([0-9.]+) s", r.stderr, flags=re.M)]
    dead = [ln for ln in r.stderr.splitlines() if "anchor 2" in ln and "dead" in ln]
    assert dead and times and max(times) < 5.0, r.stderr   # seconds since the start, not the host's uptime
