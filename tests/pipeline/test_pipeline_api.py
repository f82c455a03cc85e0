"""HostPipeline's observers and stats: what replay, tune, sim_session and the classroom use
instead of reaching into it."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from uwbloc.anchors import AnchorSet
from uwbloc.estimate.status import StatusEvent
from uwbloc.host_settings import parse_host
from uwbloc.link.clock import MonotonicClock, SteppedClock
from uwbloc.pipeline.pose import Pose
from uwbloc.pipeline.runner import HostPipeline, PollResult
from uwbloc.recording import RangeLog
from uwbloc.replay import ReplayTransport, run_replay

from .test_pipeline_timing import TAG as DECK_TAG
from .test_pipeline_timing import DeckLink, room

TAG = np.array([2.5, 3.5, 1.0])


def ranging_log(anchors: AnchorSet, seconds: float = 4.0, outlier_every: int = 13, dead: int | None = None,
                seed: int = 3) -> RangeLog:
    """Round-robin rangings of a tag at rest: 2 cm noise, a +0.6 m jump every `outlier_every`."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, seconds, 0.0023)
    ids = np.array(anchors.ids)[np.arange(len(t)) % len(anchors)]
    true = np.linalg.norm(TAG - anchors.positions[np.arange(len(t)) % len(anchors)], axis=1)
    d = true + rng.normal(0, 0.02, len(t)) + np.where(np.arange(len(t)) % outlier_every == 7, 0.6, 0.0)
    if dead is not None:
        d[(ids == dead) & (t > seconds / 2)] = 0.0
    return RangeLog(t, ids, np.round(d * 1000).astype(np.int64))


def test_observers_see_every_pose_event_and_poll(tmp_path: Path) -> None:
    anchors = room(6)
    log = ranging_log(anchors, dead=3)
    transport = ReplayTransport(log, anchors.ids)
    pipeline = HostPipeline(transport, anchors, parse_host({"method": "seed"}))
    poses: list[Pose] = []
    events: list[StatusEvent] = []
    polls: list[PollResult] = []
    pipeline.on_pose(poses.append)
    pipeline.on_event(events.append)
    pipeline.on_batch(polls.append)
    yielded = list(pipeline.run(transport.t_end - transport.clock.now()))
    assert poses == yielded and len(poses) > 100
    assert [r.pose for r in polls if r.pose is not None] == poses  # one PollResult per poll, pose included
    assert all(r.batch.t >= prev.batch.t for prev, r in zip(polls, polls[1:]))
    assert any(e.anchor_id == 3 and e.kind == "dead" for e in events) and pipeline.events == tuple(events)
    st = pipeline.stats
    assert st.poses == len(poses) and st.ok_poses == sum(p.ok for p in poses)
    assert st.latency.count == len(poses) and st.latency.p50_s is not None and st.latency.p50_s > 0
    assert st.polls.ticks >= len(polls) and st.restored_connections == 0
    # eq. 5.2 on the host (method seed): the jumps were limited, and counted per anchor
    assert set(st.host_corrections) == set(anchors.ids) and sum(st.host_corrections.values()) > 20


def test_a_replay_reports_the_readings_the_host_corrected(tmp_path: Path) -> None:
    anchors = room(6)
    metrics = run_replay(anchors, ranging_log(anchors), parse_host({"method": "seed"}), tmp_path / "est.csv")
    corrected = {a: m["corrected"] for a, m in metrics["anchors"].items()}
    assert sum(corrected.values()) > 20 and all(v > 0 for v in corrected.values())


class _Rebooting(DeckLink):
    """A link that reports one restored connection after its first polls (a rebooted deck)."""

    def __init__(self, anchors: AnchorSet) -> None:
        super().__init__(anchors, SteppedClock(), rtt_s=0.002)
        self.restored = 0
        self.config_requests = 0

    @property
    def restored_connections(self) -> int:
        return self.restored

    def request(self, packet: bytes, timeout_s: float, accept=None) -> bytes | None:  # type: ignore[no-untyped-def]
        self.config_requests += packet[:2] == bytes([0x01, 0x04])  # app_poll CONFIG
        return super().request(packet, timeout_s, accept)


def test_a_restored_connection_configures_the_deck_again() -> None:
    from uwbloc.protocol import AppPoll, PollKind

    anchors = room(6)
    link = _Rebooting(anchors)
    assert AppPoll(what=PollKind.CONFIG, page=0).encode()[:2] == bytes([0x01, 0x04])
    pipeline = HostPipeline(link, anchors, parse_host({"onboard_threshold_mm": 120}))
    pipeline.start()
    first = link.config_requests
    pipeline.step()
    assert link.config_requests == first  # nothing new: no configuration
    link.restored = 1
    pipeline.step()
    assert link.config_requests > first and pipeline.stats.restored_connections == 1
    assert pipeline.poller.onboard_threshold_mm == 120


def test_a_wall_clock_pipeline_keeps_counting() -> None:
    anchors = room(6)
    link = DeckLink(anchors, MonotonicClock(), rtt_s=0.0)
    pipeline = HostPipeline(link, anchors)
    pipeline.start()
    for _ in range(3):
        link.range_all(link.clock.now())
        pipeline.step()
    assert pipeline.stats.polls.ticks == 3


class _CountingOpens(DeckLink):
    def __init__(self, anchors: AnchorSet) -> None:
        super().__init__(anchors, SteppedClock(), rtt_s=0.002)
        self.opens = 0
        self.config_sets = 0

    def open(self) -> None:
        self.opens += 1

    def request(self, packet: bytes, timeout_s: float, accept=None) -> bytes | None:  # type: ignore[no-untyped-def]
        self.config_sets += packet[:1] == bytes([0x02])  # app_config_set
        return super().request(packet, timeout_s, accept)


def _fly(pipeline: HostPipeline, link: DeckLink, polls: int) -> list[Pose]:
    out = []
    for _ in range(polls):
        link.range_all(link.clock.now())
        link.clock.sleep_until(link.clock.now() + 0.015)
        pose = pipeline.step()
        if pose is not None:
            out.append(pose)
    return out


def test_new_anchors_take_effect_at_the_next_poll_on_the_same_link() -> None:
    import threading

    from uwbloc.protocol import PROTO_VERSION, AppConfigSet

    anchors = room(6)
    link = _CountingOpens(anchors)
    assert AppConfigSet(anchor_count=1, anchor_ids=(1,) + (0,) * 15, threshold_mm=0, rho_permille=0,
                        proto_version=PROTO_VERSION).encode()[:1] == bytes([0x02])
    pipeline = HostPipeline(link, anchors)
    pipeline.start()
    before = _fly(pipeline, link, 40)
    assert np.linalg.norm(before[-1].position - DECK_TAG) < 0.05
    # The room's frame moved (an offset applied on the teacher's dashboard), from another thread.
    offset = np.array([1.0, -0.5, 0.25])
    moved = AnchorSet(anchors.ids, anchors.positions + offset)
    t = threading.Thread(target=pipeline.set_anchors, args=(moved,))
    t.start()
    t.join()
    sets = link.config_sets
    after = _fly(pipeline, link, 40)
    assert pipeline.anchors is moved and link.config_sets == sets  # same ids: the deck is not told anything
    # A fresh localizer: no slow drift from the old frame to the new one.
    errors = [float(np.linalg.norm(p.position - (DECK_TAG + offset))) for p in after]
    assert max(errors[3:]) < 0.1, errors[:6]
    # One anchor less: the deck is configured with the new ids.
    fewer = AnchorSet(moved.ids[:5], moved.positions[:5])
    pipeline.set_anchors(fewer)
    link.anchors = AnchorSet(anchors.ids[:5], anchors.positions[:5])  # the deck ranges what it is told to
    last = _fly(pipeline, link, 40)
    assert pipeline.poller.anchor_ids == fewer.ids and link.config_sets == sets + 1
    assert np.linalg.norm(last[-1].position - (DECK_TAG + offset)) < 0.05
    assert link.opens == 1 and pipeline.stats.poses == len(before) + len(after) + len(last)
    assert set(pipeline.stats.host_corrections) == set(anchors.ids)  # counted across the switches
