"""The classroom's one touch point with the host pipeline (`uwbloc.pipeline.runner.HostPipeline`).

A station runs the pipeline on its Crazyflie's transport, in a thread, whenever it has anchor
positions from the teacher, and turns every `Pose` into a `UwbPose` (Unix time, plain tuples) and
every anchor `StatusEvent` into an `AnchorStatus`. New anchors (an offset, a mirror, another file)
go to the running pipeline (`HostPipeline.set_anchors`): the link to the Crazyflie is not dropped.
A link lost for good (the transport gave up) closes the pipeline; a new one opens the transport
again after RETRY_S. Without anchors (a teacher started afresh) the station stops polling.

Everything this module uses of the pipeline, in one list (the rest of the classroom never imports
it): HostPipeline(transport, anchors, settings), .on_pose(cb), .on_event(cb), .set_anchors(a),
.run(should_stop=...), .close(), Pose.{t, position, velocity, roll_deg, pitch_deg, yaw_deg, ok,
status, latency_s}, StatusEvent.{anchor_id, kind, message, condition}, HostSettings, and
Transport.{uri, clock, close}.
"""
from __future__ import annotations

import dataclasses
import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from uwbloc.anchors import AnchorSet
from uwbloc.estimate.status import StatusEvent
from uwbloc.link.transport import LinkError, Transport
from uwbloc.pipeline.deck_config import PollError
from uwbloc.pipeline.pose import Pose
from uwbloc.pipeline.runner import HostPipeline, HostSettings
from uwbloc.pipeline.slots import check_slots

from .localisation import UwbPose

log = logging.getLogger("uwbloc.classroom.pipeline")

#: After the link is lost for good (the transport gave up), try again after this long.
RETRY_S = 2.0


@dataclass(frozen=True)
class AnchorStatus:
    t: float              # Unix time
    anchor: int
    kind: str             # dead | failing | biased | implausible | recovered
    condition: str | None  # for "recovered": the condition that cleared
    message: str


def check_slot_assignment(slots: int | None, slot: int | None,
                          where: str = "assignment ") -> tuple[int, int | None]:
    """A (slot count, slot) as the deck takes them (the registry's, an assignment's); ConfigError
    naming `where` when impossible."""
    n, slot = check_slots(slots, slot, where)
    return n or 0, slot


class PipelineLink:
    """Runs HostPipeline in a thread on the current anchors. Callbacks run in that thread."""

    def __init__(self, transport: Transport, settings: HostSettings,
                 on_pose: Callable[[UwbPose], None], on_anchor: Callable[[AnchorStatus], None],
                 on_link: Callable[[str, str], None]) -> None:
        self._transport = transport
        self._settings = settings
        self._on_pose = on_pose
        self._on_anchor = on_anchor
        self._on_link = on_link           # (state: waiting | connecting | ok | lost, message)
        self._anchors: AnchorSet | None = None
        self._pipeline: HostPipeline | None = None
        self._cv = threading.Condition()
        self._stop = False
        self.poses = 0
        self.ok_poses = 0
        self.extpos_sent = 0      # external positions handed to the Crazyflie (send_external_position)
        self._thread = threading.Thread(target=self._run, name="host pipeline", daemon=True)
        self._thread.start()

    @property
    def uri(self) -> str:
        return self._transport.uri

    def set_anchors(self, anchors: AnchorSet | None) -> None:
        """Fly on these anchors from the next poll (None: stop polling)."""
        with self._cv:
            if anchors == self._anchors:
                return
            self._anchors = anchors
            if anchors is not None and self._pipeline is not None:
                self._pipeline.set_anchors(anchors)
            self._cv.notify_all()

    def send_external_position(self, position: tuple[float, float, float]) -> None:
        """The pose to the Crazyflie's onboard estimator while the link is up (counted); dropped
        while it is down, like the poses themselves."""
        pipeline = self._pipeline
        if pipeline is None or not pipeline.started:
            return
        try:
            self._transport.send_external_position(position)
        except LinkError:
            return
        self.extpos_sent += 1

    @property
    def deck_slot(self) -> tuple[int, int]:
        """(slot count, slot) as the deck last reported them; (0, 0) before it did or without slots."""
        pipeline = self._pipeline
        return (0, 0) if pipeline is None else (pipeline.poller.slot_count, pipeline.poller.slot)

    def set_slots(self, slot_count: int, slot: int | None) -> None:
        """Range in this TWR time slot from the next poll (and in every pipeline after it)."""
        with self._cv:
            self._settings = dataclasses.replace(self._settings, slot_count=slot_count, slot=slot)
            if self._pipeline is not None:
                self._pipeline.set_slots(slot_count, slot)

    def close(self) -> None:
        with self._cv:
            self._stop = True
            self._cv.notify_all()
        self._thread.join(timeout=5.0)

    # --- the thread
    def _run(self) -> None:
        try:
            while self._next_pipeline():
                assert self._pipeline is not None
                try:
                    self._fly(self._pipeline)
                except (LinkError, PollError) as e:
                    self._on_link("lost", f"{self.uri}: {e}")
                    log.warning("%s: %s; trying again in %.0f s", self.uri, e, RETRY_S)
                    with self._cv:
                        self._cv.wait_for(lambda: self._stop, timeout=RETRY_S)
                finally:
                    with self._cv:
                        pipeline, self._pipeline = self._pipeline, None
                    pipeline.close()  # closes the transport too
        finally:
            try:
                self._transport.close()
            except LinkError:
                pass

    def _next_pipeline(self) -> bool:
        """Wait for anchors and make the pipeline that flies on them; False once closing."""
        with self._cv:
            while not self._stop and self._anchors is None:
                self._cv.wait()
            if self._stop:
                return False
            anchors = self._anchors
            assert anchors is not None
            pipeline = HostPipeline(self._transport, anchors, self._settings)
            pipeline.on_pose(self._pose_handler())
            pipeline.on_event(self._event)
            self._pipeline = pipeline
        self._on_link("connecting", f"{self.uri}: starting on {len(anchors)} anchors")
        return True

    def _fly(self, pipeline: HostPipeline) -> None:
        for _ in pipeline.run(should_stop=lambda: self._stop or self._anchors is None):
            pass
        if not self._stop:
            self._on_link("waiting", f"{self.uri}: no anchor positions: not polling")

    def _pose_handler(self) -> Callable[[Pose], None]:
        clock = self._transport.clock
        first = True

        def pose(p: Pose) -> None:
            nonlocal first
            if first:
                first = False
                self._on_link("ok", f"{self.uri}: localizing")
            to_unix = time.time() - clock.now()
            self.poses += 1
            self.ok_poses += p.ok
            att = None if p.roll_deg is None else (float(p.roll_deg), float(p.pitch_deg or 0.0),
                                                   float(p.yaw_deg or 0.0))
            self._on_pose(UwbPose(t=p.t + to_unix, position=_vec3(p.position),
                                  velocity=None if p.velocity is None else _vec3(p.velocity),
                                  attitude_deg=att, status=p.status, latency_s=p.latency_s))
        return pose

    def _event(self, ev: StatusEvent) -> None:
        self._on_anchor(AnchorStatus(time.time(), ev.anchor_id, ev.kind, ev.condition, ev.message))


def _vec3(v: np.ndarray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))
