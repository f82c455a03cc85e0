"""The self-localization token sequence of the C core (localize_engine.c, base_bridge.c, and the
anchor engine that embeds it), through cffi, on the ideal air of tests/core."""
from __future__ import annotations

from collections import Counter

import pytest

from uwbloc.core.engines import LocalizeSettings, TagEngine, TagSettings, RadioEvent
from uwbloc.protocol import (ADDR_BASE_STATION, PAN_ID, ErrorCode, MacHeader, UwbLocalize, UwbLocalizeAck,
                             decode_uwb)

from .room import Room, build_room, switch_off

POSITIONS = {1: 0.0, 2: 3.0, 3: 7.5, 4: 12.0}
ALL = 0b1111


def ranged_pairs(room: Room) -> Counter[tuple[int, int]]:
    return Counter((m.initiator, m.responder) for m in room.readings())


def test_every_anchor_ranges_every_other_in_turn() -> None:
    room = build_room(POSITIONS)
    assert room.start(rangings=3) == 0
    room.run_until_final()
    pairs = ranged_pairs(room)
    assert set(pairs) == {(i, j) for i in POSITIONS for j in POSITIONS if i != j}
    assert set(pairs.values()) == {3}
    for m in room.readings():  # exact air: the distance to a few millimetres
        assert abs(m.distance_mm - 1000 * abs(POSITIONS[m.initiator] - POSITIONS[m.responder])) <= 5
        assert m.session == 7
    # turns in id order, each anchor reporting the end of its own turn
    initiators = [m.initiator for m in room.readings()]
    assert initiators == sorted(initiators)
    turns = [m for m in room.done() if not m.final]
    assert [t.anchor for t in turns] == [1, 2, 3, 4]
    assert all(t.missing_mask == 0 and t.answered_mask == ALL & ~(1 << (t.anchor - 1)) for t in turns)
    final = room.final()
    assert final.answered_mask == ALL and final.missing_mask == 0 and final.anchor == 4
    assert room.bridge.state == 0 and room.bridge.counters["gave_up"] == 0
    for a in room.anchors.values():
        c = a.engine.localize_counters
        assert c["tokens_taken"] == 1 and c["tokens_sent"] == 1 and c["failures"] == 0
        assert not a.engine.localizing


def test_an_absent_anchor_is_named_and_the_rest_finish() -> None:
    room = build_room(POSITIONS)
    switch_off(room, 3)
    room.start(rangings=3, pair_timeout_ms=20)
    t_end = room.run_until_final()
    final = room.final()
    assert final.missing_mask == 0b0100 and final.answered_mask == 0b1011
    pairs = ranged_pairs(room)
    assert not any(3 in p for p in pairs)
    assert {p for p in pairs} == {(i, j) for i in (1, 2, 4) for j in (1, 2, 4) if i != j}
    turns = {m.anchor: m for m in room.done() if not m.final}
    assert set(turns) == {1, 2, 4}
    # anchors before it find it silent; after it was skipped, the token tells the rest not to try
    assert turns[1].missing_mask == turns[2].missing_mask == 0b0100 and turns[4].missing_mask == 0
    # the price of an absent anchor is bounded: a pair timeout per earlier holder plus the tries
    assert t_end < 2 * 0.020 + 0.1
    assert room.anchors[2].engine.localize_counters["tokens_sent"] == 5 + 1  # tries to 3, then to 4


def test_a_lost_ack_is_repeated_and_the_turn_runs_once() -> None:
    room = build_room(POSITIONS)
    dropped: list[bytes] = []

    def drop(frame: bytes, port: object) -> bool:  # the first ACK of anchor 2, for every receiver
        m = decode_uwb(frame)
        if isinstance(m, UwbLocalizeAck) and m.hdr.src == 2 and not dropped:
            dropped.append(frame)
        return frame in dropped

    room.air.drop = drop
    room.start(rangings=2)
    room.run_until_final()
    assert dropped
    a1, a2 = room.anchors[1].engine, room.anchors[2].engine
    assert a1.localize_counters["tokens_sent"] == 2       # the token again, once
    assert a2.localize_counters["duplicates"] == 1         # answered with an ACK only
    assert a2.localize_counters["tokens_taken"] == 1       # one turn
    assert set(ranged_pairs(room).values()) == {2}
    assert room.final().answered_mask == ALL


def test_a_token_the_base_never_gets_back_ends_on_its_silence_limit() -> None:
    room = build_room(POSITIONS)

    def drop(frame: bytes, port: object) -> bool:
        m = decode_uwb(frame)
        return isinstance(m, UwbLocalize) and m.hdr.dst == ADDR_BASE_STATION

    room.air.drop = drop
    room.start(rangings=2, pair_timeout_ms=20)
    t_end = room.run_until_final()
    final = room.final()
    assert final.anchor == 0                           # gave up
    assert final.answered_mask == ALL                  # every turn was reported
    assert room.bridge.counters["gave_up"] == 1
    assert room.anchors[4].engine.localize_counters["tokens_sent"] == 5
    silence = 4 * (0.020 + 5 * 0.002) + 0.5            # the bridge's limit for 4 anchors
    assert silence < t_end < silence + 0.2
    assert room.bridge.state == 0                      # ready for the next request
    assert room.start(session=8, rangings=1) == 0


def test_no_anchor_answers() -> None:
    room = build_room(POSITIONS)
    for a in list(room.anchors):
        switch_off(room, a)
    room.start()
    t_end = room.run_until_final()
    final = room.final()
    assert final.answered_mask == 0 and final.missing_mask == ALL and final.anchor == 0
    assert not room.readings()
    assert t_end < 4 * 5 * 0.002 + 0.05  # five tries per anchor, then the sequence is over


@pytest.mark.parametrize("kw, code", [
    ({"mask": 0}, ErrorCode.RANGE),
    ({"pair_timeout_ms": 0}, ErrorCode.RANGE),
])
def test_start_refuses_requests_that_cannot_run(kw: dict[str, int], code: ErrorCode) -> None:
    room = build_room(POSITIONS)
    assert room.start(**kw) == code
    assert room.bridge.state == 0


def test_start_refuses_while_a_sequence_runs_and_malformed_requests() -> None:
    room = build_room(POSITIONS)
    assert room.start() == 0
    assert room.bridge.state == 1
    assert room.start(session=9) == ErrorCode.STATE
    assert room.bridge.start(b"\x01\x07", 0) == ErrorCode.SHORT
    assert room.bridge.start(b"\x01\x07\x00\x0f\x00\x14\x00", 0) == ErrorCode.RANGE  # rangings = 0
    room.run_until_final()
    assert room.bridge.counters["sessions"] == 1


def test_a_repeated_token_after_the_turn_is_acknowledged_not_run() -> None:
    room = build_room(POSITIONS)
    room.start(session=11, rangings=1)
    room.run_until_final()
    before = len(room.readings())
    port = room.anchors[2]
    token = UwbLocalize(hdr=MacHeader(seq=1, pan_id=PAN_ID, dst=2, src=1), session=11, rangings=1,
                        anchor_mask=ALL, done_mask=0b0001, skipped_mask=0, base_addr=ADDR_BASE_STATION,
                        pair_timeout_ms=20)
    room.air.transmit(room.anchors[1], token.encode(), False)
    room.air.run_until(float(room.air.now) + 0.05)
    assert port.engine.localize_counters["duplicates"] == 1
    assert port.engine.localize_counters["tokens_taken"] == 1
    assert len(room.readings()) == before
    acks = [decode_uwb(f) for f in port.sent if isinstance(decode_uwb(f), UwbLocalizeAck)]
    assert acks[-1].session == 11 and acks[-1].hdr.dst == 1


def test_anchors_answer_the_tag_again_after_the_sequence() -> None:
    room = build_room(POSITIONS)
    room.start(rangings=2)
    room.run_until_final()
    tag = room.air.port(5.0)
    tag.engine = TagEngine(tag, TagSettings(pan_id=PAN_ID, address=0x0100, anchor_ids=(1, 2, 3, 4)))
    tag.deliver(RadioEvent.INIT)
    room.air.run_until(float(room.air.now) + 0.05)
    for e in tag.engine.entries():
        assert e.rangings > 3 and e.failures == 0
        assert abs(e.value_mm - 1000 * abs(POSITIONS[e.anchor_id] - 5.0)) <= 5


def test_settings_reach_the_engines() -> None:
    """Timeouts and tries are configuration, not constants: two tries for the absent anchor."""
    room = build_room(POSITIONS, LocalizeSettings(ack_timeout_us=1000, token_tries=2))
    switch_off(room, 2)
    room.start(rangings=1, pair_timeout_ms=10)
    room.run_until_final()
    assert room.anchors[1].engine.localize_counters["tokens_sent"] == 2 + 1  # to 2, then to 3
    assert room.final().missing_mask == 0b0010


def test_foreign_frames_while_holding_the_token_keep_its_deadlines() -> None:
    """A frame for someone else reaching an anchor that waits (settling, waiting for an ACK)
    must not cancel the timeout it waits for (the ideal air has no hardware frame filter)."""
    room = build_room(POSITIONS)
    room.start(rangings=2)
    noise = UwbLocalizeAck(hdr=MacHeader(seq=9, pan_id=PAN_ID, dst=0x0BAD, src=9), session=99).encode()
    stranger = room.air.port(20.0)
    stranger.engine = type("Mute", (), {"on_event": staticmethod(lambda ev, now: 0xFFFFFFFFFFFFFFFF)})()
    t = 0.0
    while room.final() is None and t < 1.0:  # a stray frame every 0.5 ms, through the whole sequence
        t += 0.0005
        room.air.run_until(t)
        room.air.transmit(stranger, noise, False)
    assert room.final() is not None and room.final().answered_mask == ALL
