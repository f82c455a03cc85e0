"""UWBManager (seed 4.3): the anchor positions and the two flags, `uwb_allowed` and `calibrated`.

Every change goes through here, with the rules of the localisation tab (seed 4.2, fig. 4.3):
  - anchors come from a self-localization (`calibrated`) or from a file loaded by hand;
  - the offset and the mirror through the xy-plane apply to self-localized anchors only;
  - UWB can be allowed only once anchor positions exist.
A refused change raises ManagerError and changes nothing. Each accepted change bumps the
revision, is saved (so a restarted teacher comes back with the same state) and is announced to
the listeners (the bus publisher, the dashboard).
"""
from __future__ import annotations

import json
import logging
import math
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from uwbloc.anchors import AnchorFileError, AnchorSet, check_geometry, parse_anchors_text
from uwbloc.calibrate.frame import mirrored, shifted

from .credentials import write_private
from .schema import UwbState

log = logging.getLogger("uwbloc.classroom.uwb")

#: An offset beyond this is a typing error (a room is not a kilometre wide).
MAX_OFFSET_M = 100.0


class ManagerError(ValueError):
    """A change the localisation tab's rules do not allow (one line, shown to the teacher)."""


class UWBManager:
    def __init__(self, state_file: str | Path | None = None) -> None:
        self.state_file = Path(state_file) if state_file is not None else None
        self._lock = threading.RLock()
        self._listeners: list[Callable[[UwbState], None]] = []
        self._state = UwbState(revision=0, changed=time.time())
        if self.state_file is not None and self.state_file.exists():
            self._state = self._load(self.state_file)

    # --- reading
    @property
    def state(self) -> UwbState:
        with self._lock:
            return self._state

    def anchors(self) -> AnchorSet | None:
        return anchor_set(self.state)

    def on_change(self, listener: Callable[[UwbState], None]) -> None:
        self._listeners.append(listener)

    # --- the tab's actions
    def load_anchors(self, anchors: AnchorSet) -> UwbState:
        """Load Anchor File: positions measured by hand (not calibrated; no offset or mirror)."""
        _usable(anchors)
        return self._change(anchors=anchors, calibrated=False, anchor_source="file", what="anchor file loaded")

    def load_anchor_text(self, text: str, source: str = "anchors file") -> UwbState:
        """The text of an anchors file (cfclient's YAML, as `uwbloc anchors` reads it)."""
        try:
            anchors = parse_anchors_text(text, source)
        except AnchorFileError as e:
            raise ManagerError(str(e)) from None
        return self.load_anchors(anchors)

    def set_calibration(self, anchors: AnchorSet) -> UwbState:
        """A successful self-localization: its positions, and the tick."""
        _usable(anchors)
        return self._change(anchors=anchors, calibrated=True, anchor_source="calibration", what="self-localized")

    def apply_offset(self, offset: tuple[float, float, float]) -> UwbState:
        if len(offset) != 3 or not all(isinstance(v, (int, float)) and math.isfinite(v) and abs(v) <= MAX_OFFSET_M
                                       for v in offset):
            raise ManagerError(f"offset: three finite numbers within +-{MAX_OFFSET_M:g} m")
        with self._lock:
            anchors = self._self_localized("an offset")
            return self._change(anchors=shifted(anchors, tuple(float(v) for v in offset)),  # type: ignore[arg-type]
                                what=f"offset ({offset[0]:+.3f}, {offset[1]:+.3f}, {offset[2]:+.3f}) m applied")

    def mirror(self) -> UwbState:
        with self._lock:
            anchors = self._self_localized("the mirror")
            return self._change(anchors=mirrored(anchors), what="mirrored through the xy-plane")

    def set_uwb_allowed(self, allowed: bool) -> UwbState:
        if not isinstance(allowed, bool):
            raise ManagerError("allowed: true or false")
        with self._lock:
            if allowed and not self._state.anchors:
                raise ManagerError("UWB can be enabled only once anchor positions exist "
                                   "(run the self-localization or load an anchors file)")
            if allowed == self._state.uwb_allowed:
                return self._state
            return self._change(uwb_allowed=allowed, what="UWB allowed" if allowed else "UWB not allowed")

    # --- internals
    def _self_localized(self, what: str) -> AnchorSet:
        st = self._state
        if st.anchor_source != "calibration":
            raise ManagerError(f"{what} applies to self-localized anchors only; "
                               + ("a manually loaded file is used as it is (seed 4.2)" if st.anchor_source == "file"
                                  else "there are no anchor positions yet"))
        anchors = anchor_set(st)
        assert anchors is not None
        return anchors

    def _change(self, *, what: str, anchors: AnchorSet | None = None, **flags: object) -> UwbState:
        with self._lock:
            old = self._state
            fields: dict[str, object] = {"uwb_allowed": old.uwb_allowed, "calibrated": old.calibrated,
                                         "anchor_source": old.anchor_source, "anchors": old.anchors}
            fields.update(flags)
            if anchors is not None:
                fields["anchors"] = {a: (float(p[0]), float(p[1]), float(p[2]))
                                     for a, p in zip(anchors.ids, anchors.positions)}
            new = UwbState(revision=old.revision + 1, changed=time.time(), **fields)  # type: ignore[arg-type]
            self._save(new)
            self._state = new
        log.info("uwb state %d: %s", new.revision, what)
        for listener in list(self._listeners):
            listener(new)
        return new

    def _save(self, st: UwbState) -> None:
        if self.state_file is not None:
            try:
                write_private(self.state_file, st.encode().decode() + "\n")
            except OSError as e:
                raise ManagerError(f"cannot save the UWB state to {self.state_file}: {e.strerror}") from None

    @staticmethod
    def _load(path: Path) -> UwbState:
        from .schema import MessageError
        try:
            return UwbState.decode(path.read_bytes())
        except (OSError, MessageError) as e:
            log.warning("%s: unusable saved UWB state (%s); starting without anchors", path, e)
            return UwbState(revision=0, changed=time.time())


def anchor_set(st: UwbState) -> AnchorSet | None:
    if not st.anchors:
        return None
    return AnchorSet.from_mapping(st.anchors)


def _usable(anchors: AnchorSet) -> None:
    # x, y must be solvable; a flat set is the seed's own (z then comes from one anchor, sec. 4.4)
    try:
        check_geometry(anchors, solve_z=False)
    except AnchorFileError as e:
        raise ManagerError(str(e)) from None
    if not np.all(np.isfinite(anchors.positions)):
        raise ManagerError("anchor positions must be finite")


def state_json(st: UwbState) -> dict[str, object]:
    """The state as the dashboard's JSON API shows it."""
    out: dict[str, object] = json.loads(st.encode())
    return out
