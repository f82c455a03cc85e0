"""The self-localization token sequence of the C core (localize_engine.c, base_bridge.c, and the
anchor engine that embeds it), through cffi, on the ideal air of tests/core."""
from __future__ import annotations

from collections import Counter

import pytest

from uwbloc.core.engines import LocalizeSettings, TagEngine, TagSettings, RadioEvent
from uwbloc.protocol import (ADDR_BASE_STATION, MAX_ANCHORS, PAN_ID, ErrorCode, LocalizeEnd, MacHeader, UwbLocalize,
                             UwbLocalizeAck, anchor_address, decode_uwb, tag_address)

from .room import Room, build_room, start_message, switch_off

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
    turns = room.turns()
    assert [t.anchor for t in turns] == [1, 2, 3, 4]
    assert all(t.missing_mask == 0 and t.answered_mask == ALL & ~(1 << (t.anchor - 1)) for t in turns)
    final = room.final()
    assert final.answered_mask == ALL and final.missing_mask == 0 and final.anchor == 4
    assert final.end == LocalizeEnd.COMPLETE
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
    turns = {m.anchor: m for m in room.turns()}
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
        if isinstance(m, UwbLocalizeAck) and m.hdr.src == anchor_address(2) and not dropped:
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
    assert final.end == LocalizeEnd.GAVE_UP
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
    assert final.answered_mask == 0 and final.missing_mask == ALL and final.end == LocalizeEnd.COMPLETE
    assert not room.readings()
    assert t_end < 4 * 5 * 0.002 + 0.05  # five tries per anchor, then the sequence is over


@pytest.mark.parametrize("ids, pair_timeout_ms, rangings", [
    ((2, 1, 3), 20, 3),    # not ascending: the list is the order of the turns
    ((1, 2, 2, 3), 20, 3),  # a repeat
    ((1, 2, 3), 0, 3),      # no pair timeout
    ((1, 2, 3), 20, 0),     # no rangings
])
def test_start_refuses_requests_that_cannot_run(ids: tuple[int, ...], pair_timeout_ms: int, rangings: int) -> None:
    room = build_room(POSITIONS)
    msg = bytearray(start_message(7, 1, ids, 1))
    msg[2], msg[-2:] = rangings, pair_timeout_ms.to_bytes(2, "little")  # past the encoder's own checks
    assert room.bridge.start(bytes(msg), 0) == ErrorCode.RANGE
    assert room.bridge.state == 0


def test_start_refuses_while_a_sequence_runs_and_malformed_requests() -> None:
    room = build_room(POSITIONS)
    assert room.start() == 0
    assert room.bridge.state == 1
    assert room.start(session=9) == ErrorCode.STATE
    assert room.bridge.start(b"\x01\x07", 0) == ErrorCode.SHORT
    no_anchor = bytearray(start_message(7, 1, (1,), 20))
    no_anchor[3] = 0
    assert room.bridge.start(bytes(no_anchor), 0) == ErrorCode.RANGE  # anchor_count = 0
    room.run_until_final()
    assert room.bridge.counters["sessions"] == 1


def test_a_repeated_token_after_the_turn_is_acknowledged_not_run() -> None:
    room = build_room(POSITIONS)
    room.start(session=11, rangings=1)
    room.run_until_final()
    before = len(room.readings())
    port = room.anchors[2]
    ids = (1, 2, 3, 4) + (0,) * (MAX_ANCHORS - 4)
    token = UwbLocalize(hdr=MacHeader(seq=1, pan_id=PAN_ID, dst=anchor_address(2), src=anchor_address(1)), session=11,
                        rangings=1, anchor_count=4, anchor_ids=ids, done_mask=0b0001, skipped_mask=0,
                        base_addr=ADDR_BASE_STATION, pair_timeout_ms=20)
    room.air.transmit(room.anchors[1], token.encode(), False)
    room.air.run_until(float(room.air.now) + 0.05)
    assert port.engine.localize_counters["duplicates"] == 1
    assert port.engine.localize_counters["tokens_taken"] == 1
    assert len(room.readings()) == before
    acks = [decode_uwb(f) for f in port.sent if isinstance(decode_uwb(f), UwbLocalizeAck)]
    assert acks[-1].session == 11 and acks[-1].hdr.dst == anchor_address(1)


def test_anchors_answer_the_tag_again_after_the_sequence() -> None:
    room = build_room(POSITIONS)
    room.start(rangings=2)
    room.run_until_final()
    tag = room.air.port(5.0)
    tag.engine = TagEngine(tag, TagSettings(pan_id=PAN_ID, address=tag_address(0), anchor_ids=(1, 2, 3, 4),
                                            follow_room=False))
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
    must not cancel the timeout it waits for (the ideal air has no hardware frame filter). One
    every 2 ms: the air destroys overlapping frames, and a 200 us frame every 0.5 ms would jam
    four frames in five, a room no sequence should be asked to finish."""
    room = build_room(POSITIONS)
    room.start(rangings=2)
    noise = UwbLocalizeAck(hdr=MacHeader(seq=9, pan_id=PAN_ID, dst=0x0BAD, src=9), session=99).encode()
    stranger = room.air.port(20.0)
    stranger.engine = type("Mute", (), {"on_event": staticmethod(lambda ev, now: 0xFFFFFFFFFFFFFFFF)})()
    t = 0.0
    while room.final() is None and t < 1.0:  # a stray frame every 2 ms, through the whole sequence
        t += 0.002
        room.air.run_until(t)
        room.air.transmit(stranger, noise, False)
    assert room.final() is not None and room.final().answered_mask == ALL


def test_anchor_ids_from_0_to_255_run_a_sequence() -> None:
    """Ids as the Crazyflie numbers them: 0 is an ordinary anchor, 255 the last; masks are by
    position in the ascending list."""
    positions = {0: 0.0, 1: 2.0, 2: 4.5, 3: 7.0, 4: 9.0, 255: 12.5}
    room = build_room(positions)
    assert room.start(rangings=2) == 0
    room.run_until_final()
    pairs = ranged_pairs(room)
    assert set(pairs) == {(i, j) for i in positions for j in positions if i != j}
    for m in room.readings():
        assert abs(m.distance_mm - 1000 * abs(positions[m.initiator] - positions[m.responder])) <= 5
    assert [t.anchor for t in room.turns()] == [0, 1, 2, 3, 4, 255]
    final = room.final()
    assert final.end == LocalizeEnd.COMPLETE and final.answered_mask == 0b111111 and final.anchor == 255


def test_anchor_0_absent_is_named_by_its_bit() -> None:
    positions = {0: 0.0, 1: 2.0, 2: 4.5, 3: 7.0}
    room = build_room(positions)
    switch_off(room, 0)
    room.start(rangings=1, pair_timeout_ms=10)
    room.run_until_final()
    assert room.final().missing_mask == 0b0001 and room.final().answered_mask == 0b1110
    assert not any(0 in (m.initiator, m.responder) for m in room.readings())


def test_the_silence_limit_does_not_wrap_for_long_timeouts() -> None:
    """tries x ack timeout x anchors exceeds 32 bits here: the limit must not come out short."""
    big = LocalizeSettings(ack_timeout_us=3_000_000_000, token_tries=255)
    room = build_room(POSITIONS, big)
    assert room.start(rangings=1, pair_timeout_ms=65535) == 0
    limit = room.bridge.ctx.silence_us
    assert limit == 4 * (65535 * 1000 + 255 * 3_000_000_000) + room.bridge.ctx.silence_margin_us
    assert room.bridge.deadline <= limit  # the watchdog is far off, the token engine's deadline first


def test_a_base_station_whose_receiver_will_not_restart_recovers() -> None:
    """The base station passes the token, hears the ACK, and its radio then refuses to listen
    twice (an SPI glitch): it retries instead of missing every report of the session."""
    room = build_room(POSITIONS)
    assert room.start(rangings=2) == 0
    room.base.fail["rx_start"] = 2  # the next two receiver starts: right after the first ACK
    room.run_until_final()
    assert room.bridge.counters["radio_errors"] == 2
    final = room.final()
    assert final.end == LocalizeEnd.COMPLETE and final.answered_mask == ALL
    assert set(ranged_pairs(room).values()) == {2}  # no report lost to the glitch
