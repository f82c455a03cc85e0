"""The station's adapter to the host pipeline, on a deck that answers in real time: poses flow
once anchors come, new anchors reach the running pipeline over the same open link, a lost link
is reported and opened again, no anchors stop the polling, and close() closes the link."""
from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import pytest

from uwbloc.anchors import AnchorSet
from uwbloc.classroom import pipeline_link
from uwbloc.classroom.localisation import UwbPose
from uwbloc.classroom.pipeline_link import AnchorStatus, PipelineLink
from uwbloc.estimate.config import EkfConfig, LocalizerConfig
from uwbloc.link.clock import MonotonicClock
from uwbloc.link.transport import LinkError
from uwbloc.pipeline.runner import HostSettings

from ..pipeline.test_pipeline_timing import TAG, DeckLink, room
from .conftest import wait_until

pytestmark = pytest.mark.timeout(60)


class LiveDeck(DeckLink):
    """Every anchor has just ranged the tag whenever the host asks; `fail` unplugs the link."""

    def __init__(self, anchors: AnchorSet) -> None:
        super().__init__(anchors, MonotonicClock(), rtt_s=0.0)
        self.opens = 0
        self.closes = 0
        self.fail = False

    def open(self) -> None:
        if self.fail:
            raise LinkError("deck://: no such Crazyflie")
        self.opens += 1

    def close(self) -> None:
        self.closes += 1

    def request(self, packet: bytes, timeout_s: float,
                accept: Callable[[bytes], bool] | None = None) -> bytes | None:
        if self.fail:
            raise LinkError("deck://: link lost")
        self.range_all(self.clock.now())
        return super().request(packet, timeout_s, accept)


def test_the_station_flies_on_the_anchors_it_is_given(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(pipeline_link, "RETRY_S", 0.2)
    anchors = room(6)
    deck = LiveDeck(anchors)
    poses: list[UwbPose] = []
    links: list[str] = []
    events: list[AnchorStatus] = []
    # a deck with exact ranges: a host told its radios are calibrated (no per-anchor bias states,
    # which a Crazyflie that never moves cannot observe: its position std would stay above 'ok')
    ekf = dataclasses.replace(EkfConfig(), anchor_bias_std_m=0.0, anchor_bias_drift_std_m=0.0)
    settings = HostSettings(localizer=dataclasses.replace(LocalizerConfig(), ekf=ekf))
    link = PipelineLink(deck, settings, poses.append, events.append, lambda state, msg: links.append(state))
    try:
        assert wait_until(lambda: len(poses) > 5, 1.0) is None  # no anchors yet: nothing polled
        assert deck.opens == 0
        link.set_anchors(anchors)
        assert wait_until(lambda: len(poses) > 20, 10.0) is not None
        assert links[:2] == ["connecting", "ok"]
        assert np.linalg.norm(np.array(poses[-1].position) - TAG) < 0.05

        # An offset applied on the dashboard: the running pipeline takes it, the link stays open.
        offset = np.array([1.0, -0.5, 0.25])
        link.set_anchors(AnchorSet(anchors.ids, anchors.positions + offset))
        assert wait_until(lambda: np.linalg.norm(np.array(poses[-1].position) - (TAG + offset)) < 0.05, 10.0)
        assert deck.opens == 1 and deck.closes == 0 and links.count("connecting") == 1

        # The link lost for good: said so, and opened again by a new pipeline.
        deck.fail = True
        assert wait_until(lambda: "lost" in links, 10.0) is not None
        deck.fail = False
        assert wait_until(lambda: deck.opens == 2 and links[-1] == "ok", 10.0) is not None
        n = len(poses)
        assert wait_until(lambda: len(poses) > n + 10, 10.0) is not None

        # No anchors any more: polling stops.
        link.set_anchors(None)
        assert wait_until(lambda: links[-1] == "waiting", 10.0) is not None
        n = len(poses)
        assert wait_until(lambda: len(poses) > n, 0.5) is None
        assert link.poses == len(poses) and link.ok_poses > 0
    finally:
        link.close()
    assert deck.closes >= 2  # the lost link's pipeline, then the station's end
    assert events == []  # every anchor ranged every poll: none judged failing
