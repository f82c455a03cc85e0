"""A student station: its Crazyflie's host pipeline, the LocalisationServer, and the bus.

The station is named after the Crazyflie it flies. It hears the teacher's UWB state (anchors and
the permission), its assignment (flying area, URI) and its Crazyflie's motion-capture stream;
it publishes the pose its LocalisationServer chooses, its status, and its anchors' health, all
under its own key prefix, and it is present (liveliness) as long as it runs.

Without the teacher it keeps flying on what it last heard (anchors, permission, area); the bus
reconnects by itself when the teacher is back, and the teacher's kept samples bring it up to date.
A controller in the same process takes poses with `on_pose(callback)` or `poses()`.
"""
from __future__ import annotations

import dataclasses
import logging
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

from uwbloc.configfile import ConfigError

from . import keys
from .bus import Bus, BusConfig, BusError, ServiceError
from .fanout import Fanout
from .localisation import LocalisationServer, SourceState, UwbPose
from .meters import RateMeter, Refusals
from .pipeline_link import AnchorStatus, PipelineLink, check_slot_assignment
from .schema import (AnchorEvent, Assignment, Message, MessageError, MocapPose, SelectRequest, StationPose,
                     StationStatus, UwbState)
from .uwb_manager import anchor_set

log = logging.getLogger("uwbloc.classroom.student")

STATUS_PERIOD_S = 0.5
TICK_S = 0.05          # the LocalisationServer notices a silent source this often
LINGER_S = 0.2         # at close, the last samples leave before the session goes
ASK_EVERY_S = 1.0      # without a UWB state, ask the teacher's service this often


@dataclass(frozen=True)
class StudentConfig:
    cf: str
    bus: BusConfig
    use_uwb: bool = False
    extpos: bool = False      # also hand every `ok` pose to the Crazyflie's onboard estimator (cflib extpos)


TransportFactory = Callable[[str], Any]  # uri -> an unopened Transport


class StudentRunner:
    def __init__(self, config: StudentConfig, make_transport: TransportFactory, settings: Any,
                 uri: str | None = None) -> None:
        """make_transport(uri) builds the Crazyflie's transport; uri None: the registry's."""
        self.cf = keys.check_name(config.cf)
        self.config = config
        self._make_transport = make_transport
        self._settings = settings
        self._uri = uri
        self.refused = Refusals(log)
        self._lock = threading.RLock()
        self._fanout: Fanout[StationPose] = Fanout()
        self.uwb_state: UwbState | None = None
        self.assignment: Assignment | None = None
        self._link_state = ("waiting", "no anchor positions yet")
        self._anchor_conditions: dict[int, set[str]] = {}
        self._pose_rate = RateMeter()
        self._uwb_rate = RateMeter()
        self._uwb_latency: deque[float] = deque(maxlen=64)
        self.server = LocalisationServer(self.cf, self._forward, use_uwb=config.use_uwb, on_switch=self._switched)
        self.messages: deque[str] = deque(maxlen=50)
        self.pipeline: PipelineLink | None = None
        self.published = 0
        self.bus: Bus | None = None
        self._stop = threading.Event()
        self._ticker = threading.Thread(target=self._tick_loop, name="station ticker", daemon=True)
        self._asker = threading.Thread(target=self._ask_loop, name="station asks the UWB state", daemon=True)

    # --- life
    def start(self) -> StudentRunner:
        cf = self.cf
        self.bus = bus = Bus(self.config.bus, on_wait=self._note)
        self._pose_pub = bus.publisher(keys.pose(cf))
        self._status_pub = bus.publisher(keys.status(cf), express=False)
        self._event_pub = bus.publisher(keys.event(cf), express=False)
        bus.subscribe(keys.UWB_STATE, self._on_uwb_state, history=True)
        bus.subscribe(keys.assignment(cf), self._on_assignment, history=True)
        bus.subscribe(keys.mocap(cf), self._on_mocap)
        bus.serve(keys.select(cf), self._on_select)
        bus.announce(keys.alive(cf))
        if self._uri is not None:
            self._start_pipeline(self._uri)
        self._ticker.start()
        self._asker.start()
        return self

    def close(self) -> None:
        self._stop.set()  # from here on no pose is published (nor counted)
        self._fanout.close()
        for t in (self._ticker, self._asker):
            if t.is_alive():
                t.join(timeout=2.0)
        if self.pipeline is not None:
            self.pipeline.close()
        if self.bus is not None:
            try:
                self._publish_status()
            except Exception:  # noqa: BLE001 - a last status is a courtesy; closing must go on
                pass
            time.sleep(LINGER_S)
            self.bus.close()

    def __enter__(self) -> StudentRunner:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- the controller's API
    def on_pose(self, callback: Callable[[StationPose], None]) -> None:
        """callback(pose) for every pose forwarded (on the source's thread: keep it short)."""
        self._fanout.on_item(callback)

    def poses(self, timeout_s: float | None = None) -> Iterator[StationPose]:
        """Iterate the forwarded poses; stops after timeout_s without one (None: at close())."""
        return self._fanout.items(timeout_s)

    def set_use_uwb(self, use_uwb: bool) -> None:
        """The student's "use UWB" tick (effective only while the teacher allows UWB: table 4.1)."""
        self.server.set_selection(use_uwb)
        self._publish_status()

    @property
    def source(self) -> SourceState:
        return self.server.state

    def status(self) -> StationStatus:
        now = time.monotonic()
        st = self.server.state
        age = self.server.mocap_age_s()
        lat = sorted(self._uwb_latency)
        with self._lock:
            conditions = {a: ",".join(sorted(c)) for a, c in self._anchor_conditions.items() if c}
            slots, slot = self.pipeline.deck_slot if self.pipeline is not None else (0, 0)
            extpos = self.pipeline.extpos_sent if self.pipeline is not None else 0
        return StationStatus(
            cf=self.cf, sent=time.time(), use_uwb=self.server.use_uwb, source=st.source, fallback=st.fallback,
            uwb_allowed=self.server.uwb_allowed,
            uwb_revision=self.uwb_state.revision if self.uwb_state is not None else -1,
            published=self.published, pose_rate_hz=round(self._pose_rate.hz(now), 2),
            mocap_age_ms=None if age is None else round(age * 1e3, 1), link=self._link_state[0],
            uwb_rate_hz=round(self._uwb_rate.hz(now), 2),
            uwb_latency_ms=round(lat[len(lat) // 2] * 1e3, 2) if lat else None,
            anchors=conditions, refused=self.refused.total, message=st.reason if st.source != "none"
            else st.reason + ("" if self._link_state[0] == "ok" else f" ({self._link_state[1]})"),
            slots=slots, slot=slot, extpos_sent=extpos)

    # --- bus inputs (Zenoh's threads)
    def _decode(self, cls: type[Message], payload: bytes, key: str) -> Any:
        try:
            return cls.decode(payload)
        except MessageError as e:
            self.refused.add(e.reason, f"{key}: {e}")
            return None

    def _on_uwb_state(self, key: str, payload: bytes) -> None:
        st = self._decode(UwbState, payload, key)
        if st is None:
            return
        with self._lock:
            old = self.uwb_state
            if old is not None and st.revision < old.revision and st.changed <= old.changed:
                return  # an older sample (a kept one arriving late): keep the newer
            self.uwb_state = st
        self.server.set_permission(st.uwb_allowed)
        if old is None or old.anchors != st.anchors:
            self._note(f"anchors revision {st.revision}: {len(st.anchors)} anchors"
                       + ("" if st.anchors else " (none yet: motion capture only)"))
            with self._lock:  # the pipeline judges the new anchors afresh
                self._anchor_conditions.clear()
            if self.pipeline is not None:
                self.pipeline.set_anchors(anchor_set(st))
        self._publish_status()

    def _mine(self, cls: type[Message], payload: bytes, key: str) -> Any:
        """A message about this station's Crazyflie, or None (refused and counted)."""
        msg: Any = self._decode(cls, payload, key)
        if msg is not None and msg.cf != self.cf:
            self.refused.add("foreign", f"{key}: a {cls.KIND} message for {msg.cf}")
            return None
        return msg

    def _on_assignment(self, key: str, payload: bytes) -> None:
        a = self._mine(Assignment, payload, key)
        if a is None:
            return
        self.assignment = a
        self.server.set_area(a.area)
        if a.slots is not None:
            self._use_slots(a.slots, a.slot, key)
        if self.pipeline is None and self._uri is None:
            self._start_pipeline(a.uri)

    def _on_mocap(self, key: str, payload: bytes) -> None:
        m = self._mine(MocapPose, payload, key)
        if m is not None:
            self.server.on_mocap(m)

    def _on_select(self, key: str, payload: bytes | None) -> bytes:
        if payload is None:
            raise ServiceError("select: expected {\"use_uwb\": true|false}")
        try:
            req = SelectRequest.decode(payload)
        except MessageError as e:
            self.refused.add(e.reason, f"{key}: {e}")
            raise ServiceError(f"select: {e}") from None
        self._note(f"use UWB {'ticked' if req.use_uwb else 'cleared'} on the student page")
        self.server.set_selection(req.use_uwb)
        status = self.status()
        self._status_pub.put(status.encode())
        return status.encode()

    def _use_slots(self, slots: int, slot: int | None, key: str) -> None:
        """The registry's TWR time slot for this Crazyflie (docs/classroom.md, the registry)."""
        try:
            n, slot = check_slot_assignment(slots, slot)
        except ConfigError as e:
            self.refused.add("invalid", f"{key}: {e}")
            return
        with self._lock:
            if (self._settings.slot_count, self._settings.slot) == (n, slot):
                return
            self._settings = dataclasses.replace(self._settings, slot_count=n, slot=slot)
            if self.pipeline is not None:
                self.pipeline.set_slots(n, slot)
        where = "no time slots" if n == 0 else f"time slot {'by radio address' if slot is None else slot} of {n}"
        self._note(f"the registry puts this Crazyflie in {where}")

    # --- the pipeline (its thread)
    def _start_pipeline(self, uri: str) -> None:
        with self._lock:
            if self.pipeline is not None:
                return
            self.pipeline = PipelineLink(self._make_transport(uri), self._settings, self._on_uwb_pose,
                                         self._on_anchor, self._on_link)
            st = self.uwb_state
        if st is not None:
            self.pipeline.set_anchors(anchor_set(st))

    def _on_uwb_pose(self, p: UwbPose) -> None:
        self._uwb_rate.add(time.monotonic())
        self._uwb_latency.append(p.latency_s)
        self.server.on_uwb(p)

    def _on_anchor(self, ev: AnchorStatus) -> None:
        with self._lock:
            active = self._anchor_conditions.setdefault(ev.anchor, set())
            if ev.kind == "recovered":
                active.discard(ev.condition or "")
            else:
                active.add(ev.kind)
        self._note(ev.message)
        if self.bus is not None:
            self._event_pub.put(AnchorEvent(self.cf, ev.t, ev.anchor, ev.kind, ev.message).encode())

    def _on_link(self, state: str, message: str) -> None:
        self._link_state = (state, message)
        self._note(message)

    # --- outputs
    def _forward(self, pose: StationPose) -> None:
        if self._stop.is_set():
            return
        self._pose_pub.put(pose.encode())
        self.published += 1
        if self.config.extpos and pose.status == "ok" and self.pipeline is not None:
            # only poses safe to fly on: a doubtful one must not steer the onboard estimator
            self.pipeline.send_external_position(pose.position)
        self._pose_rate.add(time.monotonic())
        self._fanout.publish(pose)

    def _switched(self, st: SourceState) -> None:
        self._note(f"source: {st.source}{' (fallback)' if st.fallback else ''}: {st.reason}")

    def _note(self, message: str) -> None:
        self.messages.append(f"{time.strftime('%H:%M:%S')} {message}")
        log.info("%s: %s", self.cf, message)

    def _publish_status(self) -> None:
        if self.bus is not None and not self.bus.closed:
            self._status_pub.put(self.status().encode())

    def _ask_loop(self) -> None:
        """Ask the UWBManager for its state (seed 4.3) until it is known: the kept sample
        normally brings it at once; the query covers a teacher whose sample did not come."""
        while self.uwb_state is None and not self._stop.wait(ASK_EVERY_S):
            bus = self.bus
            if bus is None or self.uwb_state is not None or bus.routers() == 0:
                continue
            try:
                for r in bus.query(keys.UWB_SERVICE, timeout_s=ASK_EVERY_S):
                    if r.ok:
                        self._on_uwb_state(r.key, r.payload)
            except BusError:
                pass  # closing, or the teacher went away meanwhile: ask again

    def _tick_loop(self) -> None:
        next_status = 0.0
        while not self._stop.wait(TICK_S):
            before = self.server.state
            after = self.server.tick()
            now = time.monotonic()
            if after != before or now >= next_status:
                next_status = now + STATUS_PERIOD_S
                self._publish_status()
