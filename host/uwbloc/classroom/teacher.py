"""The teacher computer: the bus's router, the UWBManager, the registry, the motion capture, and
the TeacherService's picture of the room; the dashboard drives it through the methods below.

Security: the router admits only stations with their key (one per registry name, Zenoh's
user/password authentication) and lets each publish only under its own prefix (Zenoh's access
control); every message that reaches the teacher is still checked (size, encoding, version, and
that a station speaks only for itself) and a refusal is counted and logged. Write calls need the
teacher's token; a student's "use UWB" tick needs that station's key (or the token).
"""
from __future__ import annotations

import logging
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from uwbloc.calibrate.errors import CalibrationError

from . import keys
from .areas import Area
from .bus import DEFAULT_LEASE_MS, DEFAULT_PORT, Bus, BusConfig, BusError, Publisher, StationAcl
from .calibration import SelfLocalization
from .credentials import TeacherSecrets, load_or_create, same_secret
from .meters import Refusals
from .mocap import MocapFrame, MocapRelay, MocapSource
from .registry import Registry, RegistryError
from .room import Room
from .schema import (AnchorEvent, Assignment, Message, MessageError, MocapPose, SelectRequest, StationPose,
                     StationStatus, UwbState)
from .uwb_manager import ManagerError, UWBManager, state_json

log = logging.getLogger("uwbloc.classroom.teacher")

DEFAULT_LISTEN = f"tcp/0.0.0.0:{DEFAULT_PORT}"
#: The read-only user for bridges and observers (ROS 2, logging tools).
OBSERVER = "observer"
SELECT_TIMEOUT_S = 1.0


class TeacherError(ValueError):
    """A dashboard request the teacher refuses (one line; the HTTP layer maps it to a status)."""

    def __init__(self, message: str, status: int = 400) -> None:
        super().__init__(message)
        self.status = status


@dataclass(frozen=True)
class TeacherConfig:
    state_dir: Path
    listen: tuple[str, ...] = (DEFAULT_LISTEN,)
    scouting: bool = False
    lease_ms: int = DEFAULT_LEASE_MS
    registry_file: Path | None = None       # default: <state_dir>/registry.yaml


class Teacher:
    def __init__(self, config: TeacherConfig, mocap: MocapSource | None = None,
                 self_localization: SelfLocalization | None = None) -> None:
        self.config = config
        self.mocap_source = mocap
        self.self_localization = self_localization
        self.refusals = Refusals(log)
        self.room = Room()
        self.registry = Registry.load(config.registry_file or config.state_dir / "registry.yaml")
        self.manager = UWBManager(config.state_dir / "uwb.json")
        self.secrets: TeacherSecrets = load_or_create(config.state_dir, self.registry.names(), (OBSERVER,))
        self.bus: Bus | None = None
        self.relay: MocapRelay | None = None
        self._calibrating = threading.Lock()
        self.calibration: dict[str, Any] = {"running": False, "last": None}
        self._assign_pubs: dict[str, Publisher] = {}
        self._mocap_pubs: dict[str, Publisher] = {}
        self._mocap_seq = 0
        self.started_at: float | None = None
        self._uwb_json: tuple[int, dict[str, Any]] = (-1, {})

    # --- life
    def start(self) -> Teacher:
        # Many threads share this interpreter (Zenoh's callbacks, the motion capture, the
        # dashboard): with a 1 ms switch interval a pose waits at most about that long for the
        # lock, instead of the default 5 ms behind a dashboard push.
        sys.setswitchinterval(0.001)
        names = self.registry.names()
        cfg = BusConfig(mode="router", listen=self.config.listen, scouting=self.config.scouting,
                        dictionary_file=str(self.secrets.dictionary_file),
                        access_control=StationAcl(names, (OBSERVER,)).config(), lease_ms=self.config.lease_ms)
        self.bus = bus = Bus(cfg)
        self._uwb_pub = bus.publisher(keys.UWB_STATE, history=True)
        for name in names:
            self.room.ensure(name)
            self._assign_pubs[name] = bus.publisher(keys.assignment(name), history=True)
            self._mocap_pubs[name] = bus.publisher(keys.mocap(name))
            self._publish_assignment(name)
        self._uwb_pub.put(self.manager.state.encode())
        self.manager.on_change(lambda st: self._uwb_pub.put(st.encode()))
        bus.serve(keys.UWB_SERVICE, lambda key, payload: self.manager.state.encode())
        bus.subscribe(keys.ALL_POSES, self._on_pose)
        bus.subscribe(keys.ALL_STATUS, self._on_status)
        bus.subscribe(keys.ALL_EVENTS, self._on_event)
        bus.watch_presence(keys.ALL_ALIVE, self._on_presence)
        if self.mocap_source is not None:
            self.relay = MocapRelay(self.mocap_source, self._on_frame)
            self.relay.start()
        self.started_at = time.time()
        return self

    def stop(self) -> None:
        if self.relay is not None:
            self.relay.stop()
            self.relay = None
        if self.bus is not None:
            self.bus.close()
            self.bus = None

    def __enter__(self) -> Teacher:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # --- bus inputs (Zenoh's threads)
    def _station_message(self, cls: type[Message], key: str, payload: bytes) -> Any:
        try:
            msg: Any = cls.decode(payload)
        except MessageError as e:
            self.refusals.add(f"bus_{e.reason}", f"{key}: {e}")
            return None
        station = keys.station_of(key)
        if station is None or msg.cf != station or self.registry.find(station) is None:
            self.refusals.add("bus_foreign", f"{key}: a message for {msg.cf!r} from the key of {station!r}")
            return None
        return msg

    def _on_pose(self, key: str, payload: bytes) -> None:
        received = time.time()
        pose = self._station_message(StationPose, key, payload)
        if pose is not None:
            self.room.on_pose(pose, received)

    def _on_status(self, key: str, payload: bytes) -> None:
        st = self._station_message(StationStatus, key, payload)
        if st is not None:
            self.room.on_status(st)

    def _on_event(self, key: str, payload: bytes) -> None:
        ev = self._station_message(AnchorEvent, key, payload)
        if ev is not None:
            self.room.on_event(ev)

    def _on_presence(self, key: str, alive: bool) -> None:
        station = keys.station_of(key)
        if station is not None and self.registry.find(station) is not None:
            self.room.on_presence(station, alive)

    def _on_frame(self, frame: MocapFrame) -> None:
        self._mocap_seq += 1
        for body in frame.bodies:
            pub = self._mocap_pubs.get(body.name)
            if pub is None:
                continue  # a rigid body that is not a registered Crazyflie
            m = MocapPose(body.name, self._mocap_seq, frame.t, body.position, body.quaternion)
            pub.put(m.encode())
            self.room.on_mocap(m)

    def _publish_assignment(self, name: str) -> None:
        e = self.registry.get(name)
        pub = self._assign_pubs.get(name)
        if pub is not None:
            pub.put(Assignment(e.name, e.address, e.uri, e.student, e.area, int(time.time() * 1000),
                               self.registry.slot_count, self.registry.slot_of(e)).encode())

    # --- what the dashboard shows
    def snapshot(self) -> dict[str, Any]:
        st = self.manager.state
        if self._uwb_json[0] != st.revision:
            self._uwb_json = (st.revision, state_json(st))
        uwb = self._uwb_json[1]
        entries = self.registry.entries()
        areas = {e.name: e.area.to_mapping() if e.area is not None else None for e in entries}
        students = {e.name: e.student for e in entries}
        room = self.room.snapshot(areas, students)
        for e in entries:  # the slot the registry assigns, beside the one the deck reports
            if e.name in room["students"]:
                room["students"][e.name]["slot"] = self.registry.slot_of(e)
        health = self.relay.health() if self.relay is not None else None
        return {
            "v": keys.VERSION,
            "t": time.time(),
            "anchors": uwb["anchors"],
            "uwb_allowed": st.uwb_allowed,
            "calibrated": st.calibrated,
            "anchor_source": st.anchor_source,
            "revision": st.revision,
            "calibration": dict(self.calibration, available=self.self_localization is not None),
            "students": room["students"],
            "anchor_health": room["anchor_health"],
            "events": room["events"],
            "mocap": None if health is None else {
                "source": health.description, "rate_hz": round(health.rate_hz, 1),
                "age_ms": None if health.age_ms is None else round(health.age_ms, 1), "bodies": health.bodies,
                "healthy": health.healthy, "error": health.error},
            "refused": self.refusals.to_dict(),
        }

    # --- what the dashboard changes (each raises TeacherError, changing nothing, when refused)
    def check_token(self, token: str | None) -> bool:
        return same_secret(token, self.secrets.token)

    def check_station_key(self, cf: str, token: str | None) -> bool:
        key = self.secrets.station_keys.get(cf)
        return key is not None and same_secret(token, key)

    def _manager(self, fn: Callable[..., UwbState], *args: Any) -> UwbState:
        try:
            return fn(*args)
        except ManagerError as e:
            raise TeacherError(str(e), 409) from None

    def set_uwb_allowed(self, allowed: bool) -> UwbState:
        return self._manager(self.manager.set_uwb_allowed, allowed)

    def load_anchor_text(self, text: str, source: str) -> UwbState:
        return self._manager(self.manager.load_anchor_text, text, source)

    def apply_offset(self, offset: tuple[float, float, float]) -> UwbState:
        return self._manager(self.manager.apply_offset, offset)

    def mirror(self) -> UwbState:
        return self._manager(self.manager.mirror)

    def calibrate(self) -> UwbState:
        """Run the self-localization (blocks for its duration, a few seconds)."""
        if self.self_localization is None:
            raise TeacherError("no base station: start the teacher with --base-station DEV", 409)
        if not self._calibrating.acquire(blocking=False):
            raise TeacherError("a self-localization is already running", 409)
        try:
            self.calibration = {"running": True, "last": None}
            try:
                anchors = self.self_localization.run()
            except CalibrationError as e:
                self.calibration = {"running": False, "last": f"failed: {e}"}
                raise TeacherError(f"self-localization failed: {e}", 502) from None
            st = self._manager(self.manager.set_calibration, anchors)
            self.calibration = {"running": False, "last": f"ok: {len(anchors)} anchors located"}
            return st
        finally:
            self._calibrating.release()

    def set_area(self, cf: str, area: Area | None) -> None:
        if self.registry.find(cf) is None:
            raise TeacherError(f"no Crazyflie named {cf!r} in the registry", 404)
        self.registry.update(cf, area=area)
        self._publish_assignment(cf)

    def set_slot(self, cf: str, slot: int | None) -> None:
        """Put `cf` in TWR time slot `slot` of the registry's slots (None: its radio address's);
        its station moves its deck there without a restart. Refused (409) when it would share a
        slot or the registry has no slot count."""
        if self.registry.find(cf) is None:
            raise TeacherError(f"no Crazyflie named {cf!r} in the registry", 404)
        try:
            self.registry.update(cf, slot=slot)
        except RegistryError as e:
            raise TeacherError(str(e), 409) from None
        self._publish_assignment(cf)

    def select(self, cf: str, use_uwb: bool) -> StationStatus:
        """Relay a student's "use UWB" tick to its station; its reply is the station's new status."""
        if self.registry.find(cf) is None:
            raise TeacherError(f"no Crazyflie named {cf!r} in the registry", 404)
        assert self.bus is not None
        try:
            replies = self.bus.query(keys.select(cf), SelectRequest(use_uwb).encode(), SELECT_TIMEOUT_S)
        except BusError as e:
            raise TeacherError(str(e), 503) from None
        for r in replies:
            if not r.ok:
                raise TeacherError(f"station {cf} refused: {r.payload.decode(errors='replace')}", 409)
            try:
                st = StationStatus.decode(r.payload)
            except MessageError as e:
                self.refusals.add(f"bus_{e.reason}", f"reply of {cf}: {e}")
                continue
            self.room.on_status(st)
            return st
        raise TeacherError(f"station {cf} is not connected", 503)

