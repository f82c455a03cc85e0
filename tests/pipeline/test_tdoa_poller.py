"""The TDoA poller against the deck's own table (tdoa_table.c) when the table changes between
the pages of one latch: a full table gives a latched pair's place to a new one and the latch's
list shrinks and shifts. The host takes each pair once, as it was latched, and no empty entry."""
from __future__ import annotations

import itertools

from uwbloc.core.engines import NullRadio, TagSettings
from uwbloc.core.tdoa_engines import TagNode, TdoaTagSettings
from uwbloc.pipeline.tdoa_poller import TdoaPoller
from uwbloc.protocol import ADDR_TAG_BASE, PAN_ID, TDOA_PAIRS, AppType, PollKind

from .test_deck_config import DeckLink


class ChangingDeck(DeckLink):
    """After the deck latches (page 0), new pairs arrive before the next page is asked for."""

    def __init__(self, node: TagNode, arriving: list[tuple[int, int]]) -> None:
        super().__init__(node)
        self.arriving = arriving

    def request(self, packet: bytes, timeout_s: float, accept=None):  # type: ignore[no-untyped-def]
        reply = super().request(packet, timeout_s, accept)
        if packet[:3] == bytes([AppType.POLL, PollKind.TDOA, 0]):
            for a, b in self.arriving:
                self.node.tdoa_add(a, b, 1000 * (10 * a + b), 2000)
        return reply


def test_pages_of_a_latch_that_shrinks_bring_each_pair_once() -> None:
    node = TagNode(NullRadio(), TagSettings(pan_id=PAN_ID, address=ADDR_TAG_BASE), TdoaTagSettings(PAN_ID))
    link = ChangingDeck(node, [])
    poller = TdoaPoller(link)
    poller.configure()  # listening: the deck serves its TDoA pages
    pairs = list(itertools.combinations(range(1, 9), 2))
    for a, b in pairs[:TDOA_PAIRS]:  # a full table
        node.tdoa_add(a, b, 1000 * (10 * a + b), 1000)
    link.arriving = pairs[TDOA_PAIRS:TDOA_PAIRS + 3]  # three new pairs push three latched ones out
    snap = poller.poll()
    assert snap is not None
    got = list(zip(snap.anchor_a.tolist(), snap.anchor_b.tolist()))
    assert len(got) == len(set(got)) and 0 < len(got) <= TDOA_PAIRS
    assert all(a != b and (a, b) in pairs[:TDOA_PAIRS] for a, b in got)  # the latched pairs, no empty entry
    assert snap.count.min() >= 1
    for (a, b), mm in zip(got, snap.tdoa_m.tolist()):
        assert round(mm * 1000) == 10 * a + b  # each pair's own latched mean
