"""What every host pipeline shares (ranges: runner.HostPipeline; TDoA: tdoa_runner.TdoaPipeline):
the observers of its poses and polls, the pose counters, and the loop that polls on schedule.

Callbacks run in the polling thread, in the order they were registered, before `run()` yields
the pose; they must be quick (a poll is due every 15 ms). The objects they receive are not
modified by the pipeline afterwards: they may be kept.
"""
from __future__ import annotations

import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator
from typing import Generic, Protocol, TypeVar

from uwbloc.link.transport import Clock, Transport

from .poller import PollSchedule
from .pose import Pose
from .stats import PoseTally

R = TypeVar("R")  # what one poll hands its observers (PollResult, TdoaPollResult)
S = TypeVar("S", covariant=True)  # what one poll of the deck brings (Snapshot, TdoaSnapshot)


class DeckPoller(Protocol[S]):
    @property
    def clock(self) -> Clock: ...

    def poll(self) -> S | None: ...


class PipelineLoop(ABC, Generic[R, S]):
    transport: Transport

    def __init__(self, schedule: PollSchedule) -> None:
        self._schedule = schedule
        self._tally = PoseTally()
        self._pose_callbacks: list[Callable[[Pose], None]] = []
        self._batch_callbacks: list[Callable[[R], None]] = []
        self._restored = 0  # the link's restored connections seen so far

    def on_pose(self, callback: Callable[[Pose], None]) -> None:
        """Call `callback(pose)` for every pose."""
        self._pose_callbacks.append(callback)

    def on_batch(self, callback: Callable[[R], None]) -> None:
        """Call `callback(result)` for every poll that brought the table."""
        self._batch_callbacks.append(callback)

    @abstractmethod
    def start(self) -> None:
        """Open the link and set the deck up (once; run() calls it)."""

    @abstractmethod
    def step(self) -> Pose | None:
        """One poll and everything after it."""

    @abstractmethod
    def _configure(self) -> None:
        """Tell the deck what this pipeline needs of it (anchors, mode, time slot)."""

    def _poll(self, poller: DeckPoller[S]) -> tuple[S, float, float] | None:
        """The deck's table (a reconnected deck configured again first: it may have rebooted and
        forgotten), with the clock's time it arrived and the processing clock's start."""
        restored = self.transport.restored_connections
        if restored != self._restored:
            self._restored = restored
            self._configure()
        snap = poller.poll()
        if snap is None:
            return None
        return snap, poller.clock.now(), time.perf_counter()

    def run(self, duration_s: float | None = None, should_stop: Callable[[], bool] | None = None) -> Iterator[Pose]:
        """Poll until duration_s of the transport's clock has passed (forever when None)."""
        self.start()
        clock = self._schedule.clock
        t_end = None if duration_s is None else clock.now() + duration_s
        while (t_end is None or clock.now() < t_end) and not (should_stop is not None and should_stop()):
            self._schedule.wait_next()
            pose = self.step()
            if pose is not None:
                yield pose

    def _deliver(self, result: Callable[[], R], pose: Pose | None, processing_s: float) -> None:
        """Count the pose and hand the poll (made only if someone listens) and the pose out."""
        if pose is not None:
            self._tally.add(pose, processing_s)
        if self._batch_callbacks:
            made = result()
            for bcb in self._batch_callbacks:
                bcb(made)
        if pose is not None:
            for cb in self._pose_callbacks:
                cb(pose)
