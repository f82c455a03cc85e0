"""The deck's two modes on one radio (tag_node.c): the host's app_config_set selects the TWR tag
or the TDoA listener; the app channel serves the distances or the TDoA pages accordingly."""
from __future__ import annotations

from uwbloc.core.engines import RadioEvent, TagEngine, TagSettings
from uwbloc.core.tdoa_engines import TagNode, TdoaTagSettings
from uwbloc.protocol import (AppConfig, AppConfigSet, AppDistances, AppError, AppPoll, AppTdoa, ErrorCode, PollKind,
                             PROTO_VERSION, TagMode, UwbPing, decode_app, decode_uwb)

from .test_engines import PAN, TAG, ScriptedRadio
from .tdoa_room import Room, Tag

IDS = (1, 2, 3)


def config_set(mode: TagMode, ids: tuple[int, ...] = IDS, **kw: int) -> bytes:
    return AppConfigSet(anchor_count=len(ids), anchor_ids=ids + (0,) * (16 - len(ids)), rho_permille=1000,
                        proto_version=PROTO_VERSION, mode=mode, **kw).encode()


def poll(node: TagNode | TagEngine, what: PollKind, now: int = 0, page: int = 0):  # type: ignore[no-untyped-def]
    return decode_app(node.handle_app(AppPoll(what=what, page=page).encode(), now))


def make(radio: ScriptedRadio) -> TagNode:
    return TagNode(radio, TagSettings(pan_id=PAN, address=TAG, anchor_ids=IDS, ranging_gap_us=0, follow_room=False),
                   TdoaTagSettings(pan_id=PAN))


def test_the_host_switches_the_deck_between_ranging_and_listening() -> None:
    radio = ScriptedRadio()
    node = make(radio)
    node.on_event(RadioEvent.INIT, 0)
    assert node.mode == TagMode.TWR and isinstance(decode_uwb(radio.sent[-1]), UwbPing)
    cfg = poll(node, PollKind.CONFIG)
    assert isinstance(cfg, AppConfig) and cfg.mode == TagMode.TWR
    assert isinstance(poll(node, PollKind.DISTANCES), AppDistances)
    refused = poll(node, PollKind.TDOA)
    assert isinstance(refused, AppError) and refused.code == ErrorCode.STATE

    radio.ops.clear()
    reply = decode_app(node.handle_app(config_set(TagMode.TDOA), 100))
    assert isinstance(reply, AppConfig) and reply.mode == TagMode.TDOA and reply.anchor_ids[:3] == IDS
    # the PING's exchange is dropped, the radio stopped, then the receiver on for the anchors
    assert radio.ops[-2:] == ["trx_off", "rx_start"] and radio.rx_on
    assert node.deadline == node.ctx.tdoa_deadline  # nothing due while listening
    sent = len(radio.sent)
    for t in range(200, 20_000, 1000):  # no more PINGs, whatever the platform's timer says
        node.on_event(RadioEvent.TIMEOUT, t)
    assert len(radio.sent) == sent and node.ctx.twr.table.entry[0].rangings == 0
    page = poll(node, PollKind.TDOA, now=20_000)
    assert isinstance(page, AppTdoa) and page.fresh_total == 0
    node.tdoa_add(1, 2, 1_234_000, 20_500)
    page = poll(node, PollKind.TDOA, now=21_000)
    assert page.fresh_total == 1 and (page.entries[0].anchor_a, page.entries[0].anchor_b) == (1, 2)
    assert page.entries[0].tdoa_mm == 1234
    stale = poll(node, PollKind.DISTANCES)
    assert isinstance(stale, AppError) and stale.code == ErrorCode.STATE

    reply = decode_app(node.handle_app(config_set(TagMode.TWR), 30_000))
    assert isinstance(reply, AppConfig) and reply.mode == TagMode.TWR
    assert len(radio.sent) == sent + 1 and isinstance(decode_uwb(radio.sent[-1]), UwbPing)  # ranging again
    assert node.ctx.count.mode_changes == 2


def listening() -> tuple[ScriptedRadio, TagNode]:
    """A deck switched to TDoA right after power-on (its first PING on its way); the radio's
    record of ops starts afresh."""
    radio = ScriptedRadio()
    node = make(radio)
    node.on_event(RadioEvent.INIT, 0)
    node.handle_app(config_set(TagMode.TDOA), 10)
    radio.ops.clear()
    return radio, node


def test_a_frame_sent_before_the_switch_leaves_the_listener_listening() -> None:
    radio, node = listening()
    node.on_event(RadioEvent.PACKET_SENT, 20)  # the PING's TXFRS, seen after the switch
    assert radio.ops == ["trx_off", "rx_start"] and radio.rx_on


def test_an_unchanged_mode_in_a_config_set_does_not_restart_the_listener() -> None:
    radio, node = listening()
    reply = decode_app(node.handle_app(config_set(TagMode.TDOA, ids=(4, 5)), 20))
    assert isinstance(reply, AppConfig) and reply.anchor_ids[:2] == (4, 5) and radio.ops == []


def test_a_tag_that_only_ranges_refuses_tdoa_and_keeps_its_configuration() -> None:
    tag = TagEngine(ScriptedRadio(), TagSettings(pan_id=PAN, address=TAG, anchor_ids=IDS))
    refused = decode_app(tag.handle_app(config_set(TagMode.TDOA, ids=(7,)), 0))
    assert isinstance(refused, AppError) and refused.code == ErrorCode.RANGE
    cfg = poll(tag, PollKind.CONFIG)
    assert cfg.mode == TagMode.TWR and cfg.anchor_ids[:3] == IDS  # all or nothing
    assert isinstance(poll(tag, PollKind.TDOA), AppError)


def test_an_unknown_mode_is_refused() -> None:
    node = make(ScriptedRadio())
    packet = bytearray(config_set(TagMode.TWR))
    packet[AppConfigSet.OFFSETS["mode"]] = 7
    refused = decode_app(node.handle_app(bytes(packet), 0))
    assert isinstance(refused, AppError) and refused.code == ErrorCode.RANGE and node.mode == TagMode.TWR


class DeckLoop:
    """The deck app's loop around a TagNode on the scripted air: the host's requests are handled
    between radio events, and the deadline they leave is the one the timer keeps."""

    def __init__(self, node: TagNode) -> None:
        self.node = node
        self.requests: list[bytes] = []
        self.replies: list[object] = []

    def on_event(self, event: int, now_us: int) -> int:
        self.node.on_event(event, now_us)
        while self.requests:
            self.replies.append(decode_app(self.node.handle_app(self.requests.pop(0), now_us)))
        return self.node.deadline


def test_a_deck_switched_to_tdoa_in_a_room_of_tdoa_anchors_measures_time_differences() -> None:
    """Eight TDoA anchors; the deck starts as a TWR tag (its PINGs go unanswered), the host
    switches it to TDoA and the pairs come in, exact to a centimetre."""
    room = Room(slot_us=1000)
    air = room.air
    sent_by: list[str] = []
    transmit = air.transmit
    air.transmit = lambda node, *a, **k: (sent_by.append(node.name), transmit(node, *a, **k))[1]  # type: ignore
    n = air.node("deck", lambda t: (2.0, 3.0, 1.0), room.random_clock())
    deck = DeckLoop(TagNode(n, TagSettings(pan_id=PAN, address=TAG, anchor_ids=tuple(range(1, 9))),
                            TdoaTagSettings(pan_id=PAN)))
    n.engine = deck
    air.start(n)
    room.run(0.3)
    pings = sent_by.count("deck")
    assert pings > 10 and deck.node.ctx.tdoa.count.tdoas == 0
    deck.requests.append(config_set(TagMode.TDOA, ids=tuple(range(1, 9))))
    air.at(air.now + 1, lambda: n.deliver(RadioEvent.TIMEOUT))  # the next pass of the deck's loop
    room.run(0.31)
    assert isinstance(deck.replies[-1], AppConfig) and deck.replies[-1].mode == TagMode.TDOA
    room.tags.append(_as_tag(deck.node, n))  # polled and scored by the room from now on
    room.score_after_s = 0.35
    room.run(1.0)
    assert sent_by.count("deck") <= pings + 1  # at most the PING that was on its way
    samples = room.tags[-1].samples
    assert len(samples) > 100
    worst = max(abs(s.error_m) for s in samples)
    print(f"deck switched to TDoA: {len(samples)} pair means, worst {worst * 1000:.1f} mm; {pings} PINGs before")
    assert worst < 0.01, worst


def _as_tag(node: TagNode, radio):  # type: ignore[no-untyped-def]
    return Tag(radio, node, lambda t: (2.0, 3.0, 1.0))  # type: ignore[arg-type]
