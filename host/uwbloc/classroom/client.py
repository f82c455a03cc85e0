"""The controller's side in another process (or on another computer): the poses a station's
LocalisationServer forwards, from the bus. Each `StationPose` says its source (mocap or uwb),
whether it is a fallback, and whether it is inside the flying area.

    with PoseClient("cf3", teacher="tcp/127.0.0.1:7447", key_file="cf3.key") as client:
        client.on_pose(lambda p: print(p.source, p.position))   # or: for p in client.poses(): ...
"""
from __future__ import annotations

import logging
from collections.abc import Callable, Iterator
from pathlib import Path

from . import keys
from .bus import Bus, BusConfig
from .credentials import read_private
from .fanout import Fanout
from .meters import Refusals
from .schema import MessageError, StationPose, StationStatus

log = logging.getLogger("uwbloc.classroom.client")


class PoseClient:
    def __init__(self, cf: str, teacher: str | None = None, *, key_file: str | Path | None = None,
                 user: str | None = None, password: str | None = None, scouting: bool = False,
                 open_wait_s: float | None = 10.0) -> None:
        """cf: the station's Crazyflie. Credentials: the station's key file (user = cf), or an
        explicit user and password (e.g. the teacher's read-only `observer`)."""
        self.cf = keys.check_name(cf)
        if key_file is not None:
            password = read_private(key_file, f"key of station {cf}")
            user = user or cf
        self.refused = Refusals(log)
        self.status: StationStatus | None = None
        self._fanout: Fanout[StationPose] = Fanout()
        self.bus = Bus(BusConfig(mode="client", connect=(teacher,) if teacher else (), scouting=scouting,
                                 user=user, password=password, open_wait_s=open_wait_s))
        self.bus.subscribe(keys.pose(cf), self._on_pose)
        self.bus.subscribe(keys.status(cf), self._on_status)

    def on_pose(self, callback: Callable[[StationPose], None]) -> None:
        """callback(pose) for every pose (on the bus's thread: keep it short)."""
        self._fanout.on_item(callback)

    def poses(self, timeout_s: float | None = None) -> Iterator[StationPose]:
        """Iterate poses as they come; stops after timeout_s without one (None: at close())."""
        return self._fanout.items(timeout_s)

    def _on_pose(self, key: str, payload: bytes) -> None:
        try:
            pose = StationPose.decode(payload)
        except MessageError as e:
            self.refused.add(e.reason, f"{key}: {e}")
            return
        if pose.cf != self.cf:
            self.refused.add("foreign", f"{key}: a pose of {pose.cf}")
            return
        self._fanout.publish(pose)

    def _on_status(self, key: str, payload: bytes) -> None:
        try:
            self.status = StationStatus.decode(payload)
        except MessageError as e:
            self.refused.add(e.reason, f"{key}: {e}")

    def close(self) -> None:
        self._fanout.close()
        self.bus.close()

    def __enter__(self) -> PoseClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
