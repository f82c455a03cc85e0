"""Readings survive lost replies: the deck keeps a reading FRESH until a poll names the reply
that carried it, and the host names a reply only when its whole snapshot arrived. Through the
real poller and the deck's own app server, over a link that loses replies."""
from __future__ import annotations

from collections import Counter

import numpy as np

from uwbloc.estimate.types import FRESH
from uwbloc.pipeline.poller import Poller
from uwbloc.protocol import AppType
from uwbloc.recording import RangeLog
from uwbloc.replay import ReplayTransport


class LossyReplay(ReplayTransport):
    """The deck, fed from a log, behind a link that loses every `every`-th distances reply."""

    def __init__(self, log: RangeLog, anchor_ids: tuple[int, ...], every: int) -> None:
        super().__init__(log, anchor_ids)
        self.every, self.replies, self.lost = every, 0, 0

    def request(self, packet, timeout_s, accept=None):  # type: ignore[no-untyped-def]
        reply = super().request(packet, timeout_s, accept)
        if reply is not None and reply[0] == AppType.DISTANCES:
            self.replies += 1
            if self.replies % self.every == 0:
                self.lost += 1
                return None  # sent by the deck, never received
        return reply


def test_every_reading_reaches_the_host_once_despite_lost_replies() -> None:
    ids = (0, 1, 2, 3, 4, 5, 6, 255)  # two pages: a lost second page discards the whole snapshot
    rows = [(0.0123 + 0.041 * k + 0.003 * j, a, 1000 + 10 * k + j) for k in range(60) for j, a in enumerate(ids)]
    t, a, mm = (np.array(c) for c in zip(*rows))
    transport = LossyReplay(RangeLog(t, a, mm), ids, every=3)
    poller = Poller(transport)
    poller.configure(ids)
    seen: Counter[tuple[int, int]] = Counter()
    while transport.clock.now() < t[-1] + 0.1:
        poller.wait_next()
        snap = poller.poll()
        if snap is None:
            continue
        for anchor, d, flags in zip(snap.anchor_ids, snap.distances_m, snap.flags):
            if flags & FRESH:
                seen[(int(anchor), round(d * 1000))] += 1
    assert transport.lost > 50 and poller.stats.timeouts == transport.lost
    fed = set(zip(a.tolist(), mm.tolist()))
    assert set(seen) == fed             # none lost with its reply
    assert set(seen.values()) == {1}    # and none counted twice
