"""Setting the deck up over the app channel (pipeline/deck_config.py), against the firmware's
own tag node: the mode travels with the rest, a deck of another spec version is named as such."""
from __future__ import annotations

from collections.abc import Callable

import pytest

from uwbloc.core.engines import NullRadio, TagSettings
from uwbloc.core.tdoa_engines import TagNode, TdoaTagSettings
from uwbloc.link.transport import Clock, Transport
from uwbloc.pipeline.deck_config import PollError, configure_deck
from uwbloc.pipeline.poller import Poller
from uwbloc.pipeline.tdoa_poller import TdoaPoller
from uwbloc.protocol import ADDR_TAG_BASE, PAN_ID, AppType, TagMode


class DeckLink(Transport):
    """The app channel straight to a deck handler; `rewrite` edits its replies on the way."""
    uri = "test://deck"

    def __init__(self, node: TagNode) -> None:
        self.node = node
        self.requests: list[bytes] = []
        self.rewrite: Callable[[bytes], bytes] = lambda b: b

    def open(self) -> None: ...

    def close(self) -> None: ...

    def request(self, packet: bytes, timeout_s: float, accept: Callable[[bytes], bool] | None = None) -> bytes | None:
        self.requests.append(packet)
        reply = self.rewrite(self.node.handle_app(packet, 0))
        return reply if accept is None or accept(reply) else None

    @property
    def clock(self) -> Clock:
        return self

    def now(self) -> float:  # the configuration exchange needs no time
        return 0.0

    def sleep_until(self, t: float) -> None: ...


@pytest.fixture
def link() -> DeckLink:
    return DeckLink(TagNode(NullRadio(), TagSettings(pan_id=PAN_ID, address=ADDR_TAG_BASE), TdoaTagSettings(PAN_ID)))


def test_each_poller_sets_its_mode_and_keeps_the_rest(link: DeckLink) -> None:
    poller = Poller(link)
    poller.configure((3, 4, 5), threshold_mm=250, slot_count=4, slot=2)
    assert link.node.mode == TagMode.TWR and poller.anchor_ids == (3, 4, 5)
    cfg = TdoaPoller(link).configure()
    assert link.node.mode == TagMode.TDOA and cfg.mode == TagMode.TDOA
    assert (cfg.anchor_ids[:3], cfg.threshold_mm, cfg.slot_count, cfg.slot) == ((3, 4, 5), 250, 4, 2)
    sent = len(link.requests)
    TdoaPoller(link).configure()  # in force already: read, nothing sent
    assert len(link.requests) == sent + 1
    poller.configure((3, 4, 5))
    assert link.node.mode == TagMode.TWR


def test_a_deck_of_another_spec_version_is_named(link: DeckLink) -> None:
    """A version-5 deck's app_config is a byte shorter (no mode); its version is where it was."""
    def as_version_5(reply: bytes) -> bytes:
        if reply[0] != AppType.CONFIG:
            return reply
        return reply[:24] + (5).to_bytes(2, "little")
    link.rewrite = as_version_5
    with pytest.raises(PollError, match="protocol version 5, this host 6"):
        configure_deck(link, 0.01, TagMode.TWR)
