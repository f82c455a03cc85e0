"""When a reading was taken and how old a pose is: the deck's own app server (the C core) behind
a link with a known round trip, on a simulated clock and on the wall clock."""
from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import pytest

from uwbloc.anchors import AnchorSet
from uwbloc.core.engines import NullRadio, TagEngine, TagSettings
from uwbloc.estimate.types import PositionEstimate, RangeBatch
from uwbloc.link.clock import MonotonicClock, SteppedClock
from uwbloc.link.transport import Clock, Transport
from uwbloc.pipeline.runner import HostPipeline
from uwbloc.pipeline.pose import Pose
from uwbloc.protocol import ADDR_TAG_BASE, DISTANCES_PER_PAGE, PAN_ID

TAG = np.array([2.0, 3.0, 1.0])


class DeckLink(Transport):
    """The deck's app server; each request's reply is built half a round trip after it is
    sent and arrives a whole round trip after."""
    uri = "deck://"

    def __init__(self, anchors: AnchorSet, clock: Clock, rtt_s: float) -> None:
        self.deck = TagEngine(NullRadio(), TagSettings(pan_id=PAN_ID, address=ADDR_TAG_BASE,
                                                       anchor_ids=anchors.ids, stale_us=10_000_000))
        self.anchors, self._clock, self.rtt_s = anchors, clock, rtt_s

    @property
    def clock(self) -> Clock:
        return self._clock

    def open(self) -> None:
        pass

    def close(self) -> None:
        pass

    def range_all(self, t: float) -> None:
        """Every anchor ranges the tag (at rest at TAG) at instant t."""
        for i, p in enumerate(self.anchors.positions):
            self.deck.table_update(i, round(float(np.linalg.norm(TAG - p)) * 1000), round(t * 1e6))

    def request(self, packet: bytes, timeout_s: float,
                accept: Callable[[bytes], bool] | None = None) -> bytes | None:
        t0 = self._clock.now()
        self._clock.sleep_until(t0 + self.rtt_s / 2)
        reply = self.deck.handle_app(packet, round(self._clock.now() * 1e6))
        self._clock.sleep_until(t0 + self.rtt_s)
        return reply if accept is None or accept(reply) else None


def room(n: int) -> AnchorSet:
    angles = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return AnchorSet(tuple(range(1, n + 1)), np.c_[3 + 3 * np.cos(angles), 3 + 3 * np.sin(angles),
                                                   np.where(np.arange(n) % 2, 2.8, 0.2)])


def test_every_page_is_timed_by_its_own_reply() -> None:
    anchors = room(DISTANCES_PER_PAGE + 3)  # two pages of distances
    link = DeckLink(anchors, SteppedClock(10.0), rtt_s=0.008)
    pipeline = HostPipeline(link, anchors)
    batches: list[RangeBatch] = []
    pipeline.on_batch(lambda r: batches.append(r.batch))
    pipeline.start()
    t_ranged = link.clock.now() + 0.0101
    link.range_all(t_ranged)
    link.clock.sleep_until(t_ranged + 0.020)
    pipeline.step()
    (batch,) = batches
    # The deck reports each age in whole (truncated) ms; the host adds half a ms on average.
    np.testing.assert_allclose(batch.measured_t, t_ranged, atol=0.0006)


class _Slow:
    """A localizer that takes `seconds` of wall time per batch (what a heavy method would)."""

    def __init__(self, inner: object, seconds: float) -> None:
        self.inner, self.seconds = inner, seconds

    def update(self, batch: RangeBatch) -> PositionEstimate | None:
        t_end = time.perf_counter() + self.seconds
        while time.perf_counter() < t_end:
            pass
        return self.inner.update(batch)  # type: ignore[attr-defined,no-any-return]

    def __getattr__(self, name: str) -> object:
        return getattr(self.inner, name)


@pytest.mark.parametrize("wall_clock", [True, False])
def test_latency_counts_the_processing_once(wall_clock: bool) -> None:
    anchors = room(6)
    link = DeckLink(anchors, MonotonicClock() if wall_clock else SteppedClock(10.0), rtt_s=0.002)
    pipeline = HostPipeline(link, anchors)
    pipeline.localizer = _Slow(pipeline.localizer, 0.03)  # type: ignore[assignment]
    seen: list[tuple[float, Pose, float]] = []  # (newest reading, pose, clock when it came)
    newest: list[float] = []
    pipeline.on_batch(lambda r: newest.append(float(np.max(r.batch.measured_t))))
    pipeline.on_pose(lambda pose: seen.append((newest[-1], pose, link.clock.now())))
    pipeline.start()
    for _ in range(3):
        link.range_all(link.clock.now())
        link.clock.sleep_until(link.clock.now() + 0.004)
        pipeline.step()
    assert seen
    longest = pipeline.stats.processing.max_s
    assert longest is not None and longest >= 0.03
    for t_newest, pose, t_delivered in seen:
        added = pose.latency_s - (t_delivered - t_newest)
        if wall_clock:   # the clock ran through the processing: nothing to add
            assert abs(added) < 0.01, pose.latency_s
        else:            # the clock stood still: the processing is added, once
            assert 0.03 <= added <= longest
