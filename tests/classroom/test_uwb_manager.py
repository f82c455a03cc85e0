"""The UWBManager's rules (seed 4.2, 4.3): where anchors come from, what may change them, when
UWB may be allowed; a refused change changes nothing; every change is saved and announced."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from uwbloc.anchors import AnchorSet
from uwbloc.classroom.uwb_manager import ManagerError, UWBManager

ROOM = AnchorSet.from_mapping({1: (0, 0, 0), 2: (0, 6, 0), 3: (6, 0, 0), 4: (6, 6, 0), 5: (2, 3, 2.7), 6: (4, 3, 2.7)})
FILE = "1: {x: 0, y: 0, z: 0.2}\n2: {x: 0, y: 6, z: 0.2}\n3: {x: 6, y: 0, z: 0.2}\n4: {x: 6, y: 6, z: 2.5}\n"


def test_upon_launch_nothing_but_calibrate_and_load(tmp_path: Path) -> None:
    m = UWBManager(tmp_path / "uwb.json")
    st = m.state
    assert (st.anchors, st.uwb_allowed, st.calibrated, st.anchor_source) == ({}, False, False, "none")
    for refused in (lambda: m.set_uwb_allowed(True), lambda: m.apply_offset((0, 0, 1)), m.mirror):
        with pytest.raises(ManagerError):
            refused()
    assert m.state == st  # nothing changed


def test_a_manual_file_allows_uwb_but_no_offset_or_mirror(tmp_path: Path) -> None:
    m = UWBManager(tmp_path / "uwb.json")
    st = m.load_anchor_text(FILE, "room.yaml")
    assert st.anchor_source == "file" and not st.calibrated and st.anchors[4] == (6.0, 6.0, 2.5)
    with pytest.raises(ManagerError, match="manually loaded"):
        m.apply_offset((0, 0, 1))
    with pytest.raises(ManagerError, match="manually loaded"):
        m.mirror()
    assert m.set_uwb_allowed(True).uwb_allowed


def test_self_localized_anchors_take_offset_and_mirror(tmp_path: Path) -> None:
    seen = []
    m = UWBManager(tmp_path / "uwb.json")
    m.on_change(seen.append)
    m.set_calibration(ROOM)
    assert m.state.calibrated
    m.apply_offset((0.5, 0, 0.2))
    assert m.state.anchors[5] == pytest.approx((2.5, 3.0, 2.9))
    m.mirror()
    assert m.state.anchors[5] == pytest.approx((2.5, 3.0, -2.9))
    assert [s.revision for s in seen] == [1, 2, 3]
    assert m.state.calibrated  # still the self-localization, moved


def test_bad_input_changes_nothing(tmp_path: Path) -> None:
    m = UWBManager(tmp_path / "uwb.json")
    m.set_calibration(ROOM)
    before = m.state
    for bad in ("1: {x: 0}\n", "not: [yaml", "1: {x: 0, y: 0, z: 0}\n1: {x: 1, y: 1, z: 1}\n", ""):
        with pytest.raises(ManagerError):
            m.load_anchor_text(bad, "bad.yaml")
    for offset in ((float("nan"), 0, 0), (1e6, 0, 0), (0, 0)):
        with pytest.raises(ManagerError):
            m.apply_offset(offset)  # type: ignore[arg-type]
    with pytest.raises(ManagerError):
        m.set_calibration(AnchorSet.from_mapping({1: (0, 0, 0), 2: (1, 0, 0), 3: (2, 0, 0), 4: (3, 0, 0)}))  # a line
    assert m.state == before


def test_the_state_survives_a_restart(tmp_path: Path) -> None:
    m = UWBManager(tmp_path / "uwb.json")
    m.set_calibration(ROOM)
    m.set_uwb_allowed(True)
    again = UWBManager(tmp_path / "uwb.json")
    assert again.state == m.state
    assert np.allclose(again.anchors().positions, ROOM.positions)  # type: ignore[union-attr]
    assert (tmp_path / "uwb.json").stat().st_mode & 0o077 == 0


def test_a_damaged_state_file_starts_empty(tmp_path: Path) -> None:
    (tmp_path / "uwb.json").write_text("{broken")
    assert UWBManager(tmp_path / "uwb.json").state.anchors == {}
