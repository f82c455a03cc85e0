"""TWR time slots (tdma.c) in the C core, through cffi: tags and anchors on the scripted air,
with crystals that drift apart, and scripted frames for the anchor's judgement."""
from __future__ import annotations

from fractions import Fraction

import pytest

from uwbloc.core import ffi, lib
from uwbloc.core.engines import AnchorEngine, AnchorSettings, RadioEvent, TagEngine, TagSettings, TdmaState
from uwbloc.protocol import (MAX_SLOTS, PARAM_TDMA_ANCHOR_HOLD_US, PARAM_TDMA_EXCHANGE_US, PARAM_TDMA_FINAL_CUTOFF_US,
                             PARAM_TDMA_GUARD_US, PARAM_TDMA_REPLY_TIMEOUT_US, PROTO_VERSION,
                             PARAM_TDMA_SLOT_US, PARAM_TDMA_TOLERANCE_US, PHASE_UNKNOWN, SLOT_AUTO, TICK_HZ,
                             AppConfig, AppConfigSet, AppError, AppPoll, MacHeader, PollKind, UwbAnswer, UwbFinal,
                             UwbPing, anchor_address, decode_app, decode_uwb, tag_address)

from .air import AIR_TIME_S, Air, Port
from .exchange import WRAP, Clock
from .test_engines import ScriptedRadio

PAN = 0xDECA
ANCHORS = {0: 2.0, 1: 5.5, 2: 9.0, 3: 13.25}
# Every crystal at the DW1000's +-20 ppm, and two anchor clocks that wrap their 40 bits mid-run.
ANCHOR_CLOCKS = [Clock(WRAP - int(0.7 * TICK_HZ), 20.0), Clock(12_345, -20.0),
                 Clock(WRAP - int(1.9 * TICK_HZ), -13.0), Clock(987_654_321, 17.0)]


def room(tags: list[tuple[int, int, Clock, float]], anchors: dict[int, float] = ANCHORS, follow: bool = False
         ) -> tuple[Air, list[Port], dict[int, Port]]:
    """Tags (address slot, slot count, clock, power-on time) at x = 0 and anchors along a line;
    tags without slots range freely at once unless they `follow` a room's slots."""
    air = Air()
    ports = {}
    for (aid, x), clock in zip(anchors.items(), ANCHOR_CLOCKS):
        p = air.port(x, clock)
        p.engine = AnchorEngine(p, AnchorSettings(pan_id=PAN, anchor_id=aid))
        p.deliver(RadioEvent.INIT)
        ports[aid] = p
    tag_ports = []
    for slot, count, clock, start_s in tags:
        p = air.port(0.0, clock)
        p.engine = TagEngine(p, TagSettings(pan_id=PAN, address=tag_address(slot), anchor_ids=tuple(anchors),
                                            slot_count=count, follow_room=follow))
        air.at(Fraction(start_s), lambda p=p: p.deliver(RadioEvent.INIT))
        tag_ports.append(p)
    return air, tag_ports, ports


def good_rangings(tag: Port) -> int:
    return sum(e.rangings - e.failures for e in tag.engine.entries())


def schedule_phases_us(anchors: dict[int, Port], t: Fraction) -> list[float]:
    """Where each anchor's schedule is at true time t (µs into its superframe)."""
    out = []
    for p in anchors.values():
        s = p.engine.ctx.tdma
        assert s.valid
        ticks = (p.clock.stamp(t) - int(s.origin)) % WRAP % int(s.frame_ticks)
        out.append(ticks * 1e6 / TICK_HZ)
    return out


def test_two_tags_in_adjacent_slots_with_drifting_clocks_never_collide() -> None:
    air, (a, b), anchors = room([(0, 2, Clock(77, 20.0), 0.0), (1, 2, Clock(5_000_000, -20.0), 0.31)])
    air.run_until(3.0)
    assert air.collisions == 0
    for tag in (a, b):
        assert tag.engine.slots(tag.now_us()).state == TdmaState.SYNCED
        for e in tag.engine.entries():  # every anchor ranged, right distances
            assert abs(e.value_mm - ANCHORS[e.anchor_id] * 1000) <= 5
    # Slot 1 came up 0.31 s late and listened first: its PINGs were all answered, and so were slot 0's.
    assert all(p.engine.counters["out_of_slot"] == 0 for p in anchors.values())
    assert good_rangings(a) > 800 and good_rangings(b) > 650
    # Each tag's transmissions stay inside its half of the superframe: between them the air is free.
    frame = 2 * PARAM_TDMA_SLOT_US * 1e-6
    starts = [(float(tx.start), tx.src) for tx in air.log if tx.src in (a, b) and tx.start > 1.0]
    switches = sum(1 for (_, s0), (_, s1) in zip(starts, starts[1:]) if s0 is not s1)
    assert switches <= 2 * (2.0 / frame) + 2  # one hand-over per slot boundary at most
    # The anchors' clocks drifted 40 ppm apart (120 µs in 3 s, and two wrapped their 40 bits):
    # the tags' beliefs kept their schedules together.
    phases = schedule_phases_us(anchors, Fraction(3))
    spread = max(phases) - min(phases)
    assert spread < 10.0, phases


def test_without_slots_two_tags_collide_and_with_slots_they_do_not() -> None:
    clocks = (Clock(77, 20.0), Clock(5_000_000, -20.0))
    free, _, _ = room([(0, 0, clocks[0], 0.0), (1, 0, clocks[1], 0.0013)])
    free.run_until(1.0)
    slotted, tags, _ = room([(0, 4, clocks[0], 0.0), (1, 4, clocks[1], 0.0013)])
    slotted.run_until(1.0)
    assert free.collisions > 50
    assert slotted.collisions == 0 and all(good_rangings(t) > 200 for t in tags)


def test_a_tag_without_slots_switched_on_in_a_slotted_room_joins_it_in_its_address_slot() -> None:
    # Slot 0 of 4 runs; a deck the host has not configured yet (address slot 7: 7 % 4 = 3) powers on.
    air, (a, b), anchors = room([(0, 4, Clock(77, 20.0), 0.0), (7, 0, Clock(5_000_000, -20.0), 0.2)], follow=True)
    air.run_until(1.2)
    st = b.engine.slots(b.now_us())
    assert (st.slot, st.slot_count, st.state) == (3, 4, TdmaState.SYNCED)
    assert air.collisions == 0 and all(p.engine.counters["out_of_slot"] == 0 for p in anchors.values())
    assert good_rangings(b) > 200  # about nine rangings a superframe (34.4 ms) from 0.2 s on
    # The host's word then wins: another slot, at once.
    cfg = decode_app(b.engine.handle_app(AppConfigSet(anchor_count=4, anchor_ids=tuple(ANCHORS) + (0,) * 12,
                                                      threshold_mm=0, rho_permille=1000, slot_count=4, slot=1,
                                                      proto_version=PROTO_VERSION).encode(), b.now_us()))
    assert isinstance(cfg, AppConfig) and (cfg.slot, cfg.slot_count) == (1, 4)
    air.run_until(1.6)
    assert b.engine.slots(b.now_us()).state == TdmaState.SYNCED and air.collisions == 0


def test_a_lone_tag_without_slots_listens_before_it_ranges_freely() -> None:
    air, (tag,), _ = room([(0, 0, Clock(3, 1.0), 0.0)], follow=True)
    air.run_until(0.5)
    first = float(next(tx.start for tx in air.log if tx.src is tag))
    # It listened for the longest superframe and a slot before it ranged.
    assert first == pytest.approx((MAX_SLOTS + 1) * PARAM_TDMA_SLOT_US * 1e-6, rel=1e-3)
    assert tag.engine.slots(tag.now_us()).state == TdmaState.OFF and good_rangings(tag) > 100


def test_a_lone_tag_founds_the_schedule_and_ranges_only_in_its_slot() -> None:
    air, (tag,), anchors = room([(6, 4, Clock(3, 12.0), 0.0)])  # address slot 6: slot 6 % 4 = 2
    air.run_until(0.5)
    st = tag.engine.slots(tag.now_us())
    assert (st.slot, st.slot_count, st.state) == (2, 4, TdmaState.SYNCED)
    pings = [tx for tx in air.log if tx.src is tag]
    first = float(pings[0].start)
    frame = 4 * PARAM_TDMA_SLOT_US * 1e-6
    assert first >= 2 * frame  # it listened two superframes before it spoke
    # Every later PING falls in slot 2's window of the schedule its first PING founded.
    t0 = first - (2 * PARAM_TDMA_SLOT_US + PARAM_TDMA_GUARD_US) * 1e-6
    for tx in pings[1:]:
        if decode_uwb(tx.frame).ID != UwbPing.ID:
            continue
        phase_us = (float(tx.start) - t0) % frame * 1e6
        window = lib.tdma_window_of(2)
        assert window.first_us - 20 <= phase_us <= window.last_us + 20
    # This air has no turnaround time: exchanges of four frames back to back, as many as start
    # in the slot's window, in one slot of four.
    exchange_us = 4 * AIR_TIME_S * 10**6
    per_slot = (PARAM_TDMA_SLOT_US - PARAM_TDMA_GUARD_US - PARAM_TDMA_EXCHANGE_US) // exchange_us + 1
    assert good_rangings(tag) == pytest.approx((0.5 - first) / frame * per_slot, rel=0.05)
    assert all(p.engine.counters["out_of_slot"] == 0 for p in anchors.values())


def _ping(seq: int, slot: int, count: int, phase: int, src: int = 0, dst: int = anchor_address(3)) -> bytes:
    return UwbPing(hdr=MacHeader(seq=seq, pan_id=PAN, dst=dst, src=tag_address(src)), slot=slot, slot_count=count,
                   phase_us=phase).encode()


def _tick(us: float) -> int:
    return round(us * 1e-6 * TICK_HZ)


def test_anchor_ignores_an_out_of_slot_request_and_keeps_the_exchange_under_way() -> None:
    radio = ScriptedRadio()
    anchor = AnchorEngine(radio, AnchorSettings(pan_id=PAN, anchor_id=3))
    anchor.on_event(RadioEvent.INIT, 0)
    t0 = WRAP - _tick(50)  # the anchor's clock wraps 50 µs after the first PING
    radio.rx_buf, radio.rx_ts = _ping(1, 0, 4, PHASE_UNKNOWN), t0
    anchor.on_event(RadioEvent.PACKET_RECEIVED, 1_000)  # no schedule yet: the PING founds it
    ans = decode_uwb(radio.sent[-1])
    assert isinstance(ans, UwbAnswer) and (ans.slot_count, ans.phase_us) == (4, PARAM_TDMA_GUARD_US)
    radio.tx_ts = (t0 + _tick(300)) % WRAP
    deadline = anchor.on_event(RadioEvent.PACKET_SENT, 1_300)  # waiting for slot 0's FINAL
    # Slot 1's tag speaks 500 µs later, inside slot 0: no answer, and slot 0's exchange goes on.
    radio.rx_buf, radio.rx_ts = _ping(7, 1, 4, 800, src=1), (t0 + _tick(500)) % WRAP
    assert anchor.on_event(RadioEvent.PACKET_RECEIVED, 1_500) == deadline
    assert len(radio.sent) == 1 and anchor.counters["out_of_slot"] == 1
    radio.rx_buf, radio.rx_ts = UwbFinal(hdr=MacHeader(seq=1, pan_id=PAN, dst=anchor_address(3),
                                                       src=tag_address(0))).encode(), (t0 + _tick(700)) % WRAP
    anchor.on_event(RadioEvent.PACKET_RECEIVED, 1_700)
    assert decode_uwb(radio.sent[-1]).ID == 4  # the REPORT
    anchor.on_event(RadioEvent.PACKET_SENT, 1_900)
    # Slot 1 in its own window (4.5 ms + guard after slot 0's start) is answered, on the schedule.
    at_us = PARAM_TDMA_SLOT_US + PARAM_TDMA_GUARD_US + 100
    radio.rx_buf, radio.rx_ts = _ping(8, 1, 4, at_us, src=1), (t0 + _tick(at_us - PARAM_TDMA_GUARD_US)) % WRAP
    anchor.on_event(RadioEvent.PACKET_RECEIVED, 5_000)
    ans = decode_uwb(radio.sent[-1])
    assert isinstance(ans, UwbAnswer) and ans.hdr.dst == tag_address(1) and abs(ans.phase_us - at_us) <= 1
    # Just past the window's end (plus the tolerance), and with another slot count: refused.
    for ping, rx_us in ((_ping(9, 1, 4, PHASE_UNKNOWN, src=1),
                         2 * PARAM_TDMA_SLOT_US - PARAM_TDMA_EXCHANGE_US + PARAM_TDMA_TOLERANCE_US + 5),
                        (_ping(10, 1, 2, PHASE_UNKNOWN, src=1), PARAM_TDMA_SLOT_US + 400)):
        sent = len(radio.sent)
        radio.rx_buf, radio.rx_ts = ping, (t0 + _tick(rx_us - PARAM_TDMA_GUARD_US)) % WRAP
        anchor.on_event(RadioEvent.PACKET_RECEIVED, 6_000)
        assert len(radio.sent) == sent
    assert anchor.counters["out_of_slot"] == 3


def test_anchor_refuses_unslotted_pings_while_slots_run_and_answers_them_after() -> None:
    radio = ScriptedRadio()
    anchor = AnchorEngine(radio, AnchorSettings(pan_id=PAN, anchor_id=3))
    anchor.on_event(RadioEvent.INIT, 0)
    radio.rx_buf, radio.rx_ts = _ping(1, 0, 2, PHASE_UNKNOWN), 10_000
    anchor.on_event(RadioEvent.PACKET_RECEIVED, 1_000)
    anchor.on_event(RadioEvent.TIMEOUT, 1_000 + 10_000)  # its FINAL never came
    assert len(radio.sent) == 1
    radio.rx_buf = _ping(2, 0, 0, PHASE_UNKNOWN, src=9)
    anchor.on_event(RadioEvent.PACKET_RECEIVED, 20_000)
    assert len(radio.sent) == 1 and anchor.counters["out_of_slot"] == 1
    anchor.on_event(RadioEvent.PACKET_RECEIVED, 1_000 + PARAM_TDMA_ANCHOR_HOLD_US + 1)
    ans = decode_uwb(radio.sent[-1])  # the schedule is forgotten: an answer without slots
    assert isinstance(ans, UwbAnswer) and (ans.slot_count, ans.phase_us) == (0, PHASE_UNKNOWN)


def test_anchor_follows_the_tags_belief_a_little_and_never_far() -> None:
    s = ffi.new("struct tdma_schedule *")
    claim = ffi.new("struct tdma_claim *", {"slot": 0, "slot_count": 2, "phase_us": PHASE_UNKNOWN})
    phase = ffi.new("uint32_t *")
    assert lib.tdma_schedule_judge(s, claim, 1000, 0, phase) == lib.TDMA_VERDICT_ANSWER
    frame_ticks = int(s.frame_ticks)
    # The same moment one superframe on, claimed 80 µs later than the anchor sees it: an eighth.
    claim.phase_us = PARAM_TDMA_GUARD_US + 80
    assert lib.tdma_schedule_judge(s, claim, 1000 + frame_ticks, 10_000, phase) == lib.TDMA_VERDICT_ANSWER
    assert phase[0] == PARAM_TDMA_GUARD_US
    claim.phase_us = PHASE_UNKNOWN
    lib.tdma_schedule_judge(s, claim, 1000 + 2 * frame_ticks, 20_000, phase)
    assert phase[0] in (PARAM_TDMA_GUARD_US + 9, PARAM_TDMA_GUARD_US + 10)
    # A wild belief moves it by the tolerance's eighth at most.
    claim.phase_us = PARAM_TDMA_GUARD_US + 4000
    lib.tdma_schedule_judge(s, claim, 1000 + 3 * frame_ticks, 30_000, phase)
    claim.phase_us = PHASE_UNKNOWN
    lib.tdma_schedule_judge(s, claim, 1000 + 4 * frame_ticks, 40_000, phase)
    assert phase[0] - (PARAM_TDMA_GUARD_US + 10) <= PARAM_TDMA_TOLERANCE_US // 8 + 1


def test_tag_sends_no_final_when_the_answer_comes_too_late_for_its_slot() -> None:
    radio = ScriptedRadio()
    tag = TagEngine(radio, TagSettings(pan_id=PAN, address=tag_address(0), anchor_ids=(3,), slot_count=2))
    wake = tag.on_event(RadioEvent.INIT, 0)  # listening for a schedule
    assert wake > 0 and radio.sent == [] and tag.listening
    tag.on_event(RadioEvent.TIMEOUT, wake)  # nobody heard: the founding PING
    ping = decode_uwb(radio.sent[-1])
    assert isinstance(ping, UwbPing) and (ping.slot, ping.slot_count, ping.phase_us) == (0, 2, PHASE_UNKNOWN)
    tag.on_event(RadioEvent.PACKET_SENT, wake + 200)
    # The anchor places the founding PING late in slot 0 (as if it held a schedule already): the
    # next PING, once this exchange has timed out, falls 100 µs before the window's end.
    placed = PARAM_TDMA_SLOT_US - PARAM_TDMA_EXCHANGE_US - 100 - (600 + PARAM_TDMA_REPLY_TIMEOUT_US)
    hdr = MacHeader(seq=ping.hdr.seq, pan_id=PAN, dst=tag_address(0), src=anchor_address(3))
    radio.rx_buf = UwbAnswer(hdr=hdr, slot_count=2, phase_us=placed).encode()
    tag.on_event(RadioEvent.PACKET_RECEIVED, wake + 400)
    assert decode_uwb(radio.sent[-1]).ID == UwbFinal.ID
    deadline = tag.on_event(RadioEvent.PACKET_SENT, wake + 600)
    assert deadline == wake + 600 + PARAM_TDMA_REPLY_TIMEOUT_US  # in a slot, replies are waited for briefly
    tag.on_event(RadioEvent.TIMEOUT, deadline)  # the REPORT is lost; the ANSWER synced the tag
    assert tag.slots(deadline).state == TdmaState.SYNCED
    # The next PING goes out at once (still in slot 0's window), late enough that a FINAL sent
    # after the cutoff would reach, with its REPORT, into slot 1.
    sent = len(radio.sent)
    ping = decode_uwb(radio.sent[-1])
    start = deadline
    assert isinstance(ping, UwbPing) and sent == 3 and ping.phase_us == placed + (start - wake)
    cutoff = tag.on_event(RadioEvent.PACKET_SENT, start + 200)
    assert cutoff == start + PARAM_TDMA_SLOT_US - ping.phase_us - PARAM_TDMA_FINAL_CUTOFF_US
    assert cutoff < start + 200 + PARAM_TDMA_REPLY_TIMEOUT_US  # before the ANSWER's own timeout
    radio.rx_buf = UwbAnswer(hdr=MacHeader(seq=ping.hdr.seq, pan_id=PAN, dst=tag_address(0), src=anchor_address(3)),
                             slot_count=2, phase_us=ping.phase_us).encode()
    tag.on_event(RadioEvent.PACKET_RECEIVED, cutoff + 50)
    assert len(radio.sent) == sent  # given up: no FINAL
    assert tag.entries()[0].failures == 2


def test_slot_and_slot_count_over_the_app_channel() -> None:
    radio = ScriptedRadio()
    tag = TagEngine(radio, TagSettings(pan_id=PAN, address=tag_address(0x0B), anchor_ids=(1, 2, 3)))
    ids = (4, 5) + (0,) * 14

    def config_set(slot: int, count: int) -> object:
        packet = bytearray(AppConfigSet(anchor_count=2, anchor_ids=ids, threshold_mm=0, rho_permille=1000,
                                        slot_count=min(count, 16), slot=slot, proto_version=PROTO_VERSION).encode())
        packet[AppConfigSet.OFFSETS["slot_count"]] = count  # past what the host's encoder allows
        return decode_app(tag.handle_app(bytes(packet), 0))

    cfg = decode_app(tag.handle_app(AppPoll(what=PollKind.CONFIG, page=0).encode(), 0))
    assert isinstance(cfg, AppConfig) and (cfg.slot_count, cfg.slot) == (0, 0)  # the deck's default: no slots
    assert tag.ctx.tdma.follow  # ... until it hears a room that runs some
    cfg = config_set(SLOT_AUTO, 4)
    assert isinstance(cfg, AppConfig) and (cfg.slot_count, cfg.slot) == (4, 0x0B % 4)
    cfg = config_set(1, 4)
    assert isinstance(cfg, AppConfig) and (cfg.slot_count, cfg.slot) == (4, 1)
    assert tag.slots(0).slot == 1
    for slot, count in ((4, 4), (0, 17), (3, 0)):
        err = config_set(slot, count)
        assert isinstance(err, AppError)
    cfg = decode_app(tag.handle_app(AppPoll(what=PollKind.CONFIG, page=0).encode(), 0))
    assert isinstance(cfg, AppConfig) and (cfg.slot_count, cfg.slot) == (4, 1)  # nothing of a refused one applied
    assert cfg.anchor_ids[:cfg.anchor_count] == (4, 5)


def test_an_anchor_the_tags_keep_contradicting_takes_their_schedule() -> None:
    """Two tags that each founded a schedule on another anchor (a lost ANSWER, a retry): the
    anchor left on the odd one follows the tags' word after a few PINGs, not after its hold time."""
    s = ffi.new("struct tdma_schedule *")
    phase = ffi.new("uint32_t *")
    first = ffi.new("struct tdma_claim *", {"slot": 1, "slot_count": 4, "phase_us": PHASE_UNKNOWN})
    assert lib.tdma_schedule_judge(s, first, 10_000, 0, phase) == lib.TDMA_VERDICT_ANSWER  # founded
    # The room's schedule is 9.8 ms off this one: slot 1's tag says "slot 1", the anchor sees slot 2.
    at_us = PARAM_TDMA_SLOT_US + PARAM_TDMA_GUARD_US + 500
    verdicts = []
    for k in range(1, 4):
        claim = ffi.new("struct tdma_claim *", {"slot": 1, "slot_count": 4, "phase_us": at_us})
        rx = 10_000 + _tick(k * 4 * PARAM_TDMA_SLOT_US + 9_800 + 500)
        verdicts.append(lib.tdma_schedule_judge(s, claim, rx, k * 30_000, phase))
    assert verdicts == [lib.TDMA_VERDICT_REFUSE] * 2 + [lib.TDMA_VERDICT_ANSWER] and phase[0] == at_us
    # A PING its sender itself places outside its slot is no dispute (a tag out of step).
    s.disputes = 0
    wild = ffi.new("struct tdma_claim *", {"slot": 0, "slot_count": 4, "phase_us": 3 * PARAM_TDMA_SLOT_US})
    for k in range(5):
        assert lib.tdma_schedule_judge(s, wild, 10_000 + _tick(200_000 + k * 1000), 200_000, phase) \
            == lib.TDMA_VERDICT_REFUSE
