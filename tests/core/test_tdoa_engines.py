"""The TDoA engines of the C core on the scripted air: exact time differences from free-running
clocks, across the 40-bit wrap, with lost packets, a dead anchor, a rebooting anchor and stale
packets; the anchors' schedule (no master, no collisions) and distances; the clock-skew and
unit arithmetic against exact rational maths."""
from __future__ import annotations

import math
from fractions import Fraction

import pytest
from uwbloc.core import ffi, lib
from uwbloc.core.engines import CoreError, RadioEvent
from uwbloc.core.tdoa_engines import (
    TdoaAnchorEngine,
    TdoaAnchorSettings,
    TdoaTagEngine,
    TdoaTagSettings,
)
from uwbloc.protocol import (
    ADDR_BROADCAST,
    AppError,
    AppPoll,
    AppTdoa,
    MacHeader,
    PollKind,
    TdoaFlag,
    TdoaRemote,
    UwbTdoa,
    decode_app,
    decode_uwb,
)

from .air import FakeRadio
from .tdoa_air import TICK_HZ, WRAP, Clock
from .tdoa_room import PAN, ROOM, Room

CM = 0.01
C_AIR = 299_702_547


def assert_exact(samples: list, limit_m: float = CM) -> float:
    assert samples, "no TDoA reached the host"
    worst = max(abs(s.error_m) for s in samples)
    assert worst < limit_m, f"worst TDoA error {worst * 1000:.1f} mm"
    return worst


# --- the done-when: noise off, clocks +-20 ppm, a minute, past the wrap


def test_a_minute_of_tdoa_is_exact_to_a_centimetre_across_the_40_bit_wrap() -> None:
    # 1 ms slots: a minute of eight anchors in a few seconds of test time
    room = Room(slot_us=1000, ppm=20.0, seed=7)
    static = room.tag((2.0, 3.5, 1.2), Clock(WRAP - 10**10, -19_000))  # wraps 0.16 s in
    moving = room.tag(lambda t: (3 + 1.5 * math.cos(0.7 * t), 3 + 1.5 * math.sin(0.7 * t), 1 + 0.4 * math.sin(1.3 * t)))
    room.run(60.0)
    assert room.air.collisions == 0
    wraps = 60.0 * TICK_HZ / WRAP
    assert wraps > 3
    for name, tag in (("static", static), ("moving", moving)):
        worst = assert_exact(tag.samples)
        rms = math.sqrt(sum(x.error_m ** 2 for x in tag.samples) / len(tag.samples))
        counts = tag.engine.counters
        print(f"60 s, {wraps:.1f} wraps, +-20 ppm, {name} tag: {len(tag.samples)} pair means, worst "
              f"{worst * 1000:.2f} mm, rms {rms * 1000:.2f} mm, {counts['tdoas'] / 60:.0f} TDoA/s")
        assert counts["clock_outliers"] == counts["restarts"] == counts["implausible"] == 0
        # every packet gives a TDoA but each anchor's first few (its time, then the clock's)
        assert counts["tdoas"] >= room.sent() - 6 * 8
        polls = {round(s.t, 4) for s in tag.samples}
        expected = round((60.0 - 0.5) / 0.015)
        assert len(polls) >= 0.99 * expected  # a fresh TDoA in every poll
        print(f"  polls with new TDoA: {len(polls)} of {expected}")
    for n in room.anchors.values():
        c = n.engine.counters
        assert c["late"] == c["tx_errors"] == c["slot_conflicts"] == 0
        assert c["sent"] >= 0.99 * 60.0 / 0.008


def test_every_single_measurement_is_exact_not_just_the_poll_means() -> None:
    room = Room(seed=3)
    tag = room.tag((4.5, 1.0, 0.8))
    room.run(1.5, poll_period_s=0.00025)  # faster than the slots: one measurement per entry
    singles = [s for s in tag.samples if s.count == 1]
    assert len(singles) > 0.9 * len(tag.samples) > 1000
    worst = assert_exact(singles)
    print(f"single TDoA: {len(singles)} measurements, worst {worst * 1000:.2f} mm")


def test_eight_anchors_give_every_tag_2000_tdoa_a_second_and_any_number_can_listen() -> None:
    room = Room(seed=11)
    tags = [room.tag((1 + 0.4 * k, 2 + 0.3 * k, 0.5 + 0.1 * k)) for k in range(10)]
    room.run(2.0)
    assert room.air.collisions == 0  # tags never transmit
    for tag in tags:
        per_s = tag.engine.counters["tdoas"] / 2.0
        assert per_s > 1900
        assert_exact(tag.samples)
        # the host gets new data in every 15 ms poll: >= 60 updates a second and then some
        polls = sorted({round(s.t, 4) for s in tag.samples})
        assert len(polls) / (polls[-1] - polls[0]) > 60
        pairs = {(s.a, s.b) for s in tag.samples}
        assert pairs == {(1, 2), (2, 3), (3, 4), (4, 5), (5, 6), (6, 7), (7, 8), (1, 8)}


# --- faults


def test_lost_packets_cost_measurements_not_accuracy() -> None:
    room = Room(seed=5)
    tag = room.tag((2.5, 4.0, 1.5))
    rng = room.rng
    room.air.drop = lambda frame, src, dst: rng.random() < 0.2  # each receiver loses 20 %
    room.run(3.0)
    assert_exact(tag.samples)
    c = tag.engine.counters
    assert c["tdoas"] > 0.5 * room.sent()
    print(f"20 % loss: {c['tdoas'] / room.sent():.2f} TDoA per packet sent, worst "
          f"{max(abs(s.error_m) for s in tag.samples) * 1000:.2f} mm")
    # lost predecessors are bridged by older references: pairs two slots apart appear
    assert any(abs(s.b - s.a) == 2 for s in tag.samples)


def test_a_dead_anchor_leaves_an_empty_slot_and_nothing_else() -> None:
    room = Room(seed=9)
    tag = room.tag((3.0, 2.0, 1.0))
    room.air.at(10**12, lambda: room.switch_off(3))
    room.run(3.0)
    assert room.air.collisions == 0
    assert_exact(tag.samples)
    late = [s for s in tag.samples if s.t > 1.1]
    assert not any(3 in (s.a, s.b) for s in late)
    assert {(s.a, s.b) for s in late} == {(1, 2), (2, 4), (4, 5), (5, 6), (6, 7), (7, 8), (1, 8)}
    for aid, n in room.anchors.items():
        if aid != 3:
            c = n.engine.counters
            assert c["late"] == c["tx_errors"] == 0 and c["sent"] > 2.9 / 0.004


def test_an_anchor_that_reboots_rejoins_its_slot_with_a_new_clock() -> None:
    room = Room(seed=13)
    tag = room.tag((1.5, 4.5, 2.0))
    room.air.at(round(1.2 * 10**12), lambda: room.reboot(5))
    room.run(3.0)
    assert room.air.collisions == 0
    assert_exact(tag.samples)
    assert tag.engine.counters["restarts"] >= 1
    back = [s for s in tag.samples if 5 in (s.a, s.b) and s.t > 1.2]
    assert back and back[0].t < 1.2 + 0.1  # listening, learning its clock and distances: < 0.1 s
    print(f"reboot: anchor 5 back in TDoA after {(back[0].t - 1.2) * 1000:.0f} ms")
    assert {(s.a, s.b) for s in tag.samples if s.t > 1.5} >= {(4, 5), (5, 6)}


def test_stale_and_repeated_packets_are_dropped_without_disturbing_the_clock() -> None:
    room = Room(seed=17)
    tag = room.tag((2.0, 2.0, 1.0))
    captured: list[bytes] = []
    room.air.on_frame = lambda src, frame, t: captured.append(frame) if src.name == "anchor 4" else None

    def inject(frame: bytes) -> None:
        st = tag.node.state
        ffi.memmove(st.rx_buf, frame, len(frame))
        st.rx_len, st.rx_valid = len(frame), 1
        st.rx_ts = tag.node.clock.stamp(room.air.now)
        tag.node.deliver(RadioEvent.PACKET_RECEIVED)

    # an old packet of anchor 4 again (its seq now older), then its newest one a second time
    room.air.at(round(1.0 * 10**12), lambda: inject(captured[-20]))
    room.air.at(round(1.5 * 10**12), lambda: inject(captured[-1]))
    room.run(2.0)
    c = tag.engine.counters
    assert c["reordered"] == 2
    assert c["clock_outliers"] == c["restarts"] == 0
    assert_exact(tag.samples)


# --- the anchors among themselves


def test_anchors_measure_their_distances_from_the_broadcasts() -> None:
    room = Room(seed=21)
    room.run(1.0)
    for aid, n in room.anchors.items():
        d = n.engine.distances_mm()
        assert set(d) == set(room.anchors) - {aid}
        for other, mm in d.items():
            true_mm = 1000 * math.dist(room.positions[aid], room.positions[other])
            # counters truncate to their tick: DS-TWR reads half a tick (2.3 mm) short
            assert abs(mm - (true_mm - 2.35)) <= 1.5


def test_anchors_switched_on_together_settle_into_their_slots() -> None:
    room = Room(seed=23, start_spread_s=0.0)
    tag = room.tag((3.0, 3.0, 1.5))
    room.run(1.0)
    settled = room.air.collisions
    room.run(3.0)
    assert room.air.collisions == settled  # none once settled
    assert_exact([s for s in tag.samples if s.t > 1.0])


def test_two_anchors_whose_first_packets_collide_drift_apart_and_sync() -> None:
    room = Room(anchors=ROOM[:2], seed=2, start_spread_s=0.0)
    a, b = room.anchors[1], room.anchors[2]
    room.air.run_until(0.0)  # both start: each picks its own start-up wait
    # make the earlier one wait as long as the other: both first packets leave together
    early, late = sorted((a, b), key=lambda n: int(n.engine.ctx.deadline))
    early.engine.ctx.deadline = late.engine.ctx.deadline
    room.run(0.5)
    assert room.air.collisions >= 1
    before = room.air.collisions
    room.run(1.5)
    assert room.air.collisions == before
    assert a.engine.counters["heard"] > 100 and b.engine.counters["heard"] > 100


def test_two_anchors_claiming_one_slot_are_counted() -> None:
    room = Room(anchors=ROOM[:3], seed=4)
    n = room.anchors[3]
    n.engine = TdoaAnchorEngine(n, TdoaAnchorSettings(pan_id=PAN, address=3, anchor_id=3, slot=1, slot_count=3,
                                                      slot_us=500))
    room.run(0.5)
    assert sum(x.engine.counters["slot_conflicts"] for x in room.anchors.values()) > 0


# --- one anchor by hand: the packet it sends, the time it sends it


class DelayedRadio(FakeRadio):
    def __init__(self) -> None:
        super().__init__()
        self.at: list[int] = []
        self.refuse = False

    def tx_start_at(self, frame: bytes, flags: int, at: int) -> int:
        if self.refuse:
            return int(lib.UWBLOC_ERR_TIMEOUT)
        self.at.append(at)
        return self.tx_start(frame, flags)


def packet(anchor: int, seq: int, slot: int, tx_time: int, remotes: tuple[TdoaRemote, ...] = (),
           flags: TdoaFlag = TdoaFlag.TX_TIME, slot_count: int = 8, slot_us: int = 500) -> bytes:
    pad = remotes + (TdoaRemote(),) * (8 - len(remotes))
    return UwbTdoa(hdr=MacHeader(seq=seq, pan_id=PAN, dst=ADDR_BROADCAST, src=anchor), anchor=anchor, flags=flags,
                   slot=slot, slot_count=slot_count, slot_us=slot_us, tx_time=tx_time, remote_count=len(remotes),
                   remotes=pad).encode()


def test_anchor_sends_first_alone_then_in_its_slot_after_the_packet_it_hears() -> None:
    radio = DelayedRadio()
    anchor = TdoaAnchorEngine(radio, TdoaAnchorSettings(pan_id=PAN, address=3, anchor_id=3, slot=2))
    wait = anchor.on_event(RadioEvent.INIT, 0)
    assert 4000 <= wait < 8000 and radio.sent == []  # a cycle and a random part of one
    anchor.on_event(RadioEvent.TIMEOUT, wait)
    first = decode_uwb(radio.sent[-1])
    assert isinstance(first, UwbTdoa) and not first.flags & TdoaFlag.TX_TIME and radio.at == []
    assert (first.anchor, first.slot, first.hdr.dst, first.hdr.seq) == (3, 2, ADDR_BROADCAST, 1)
    radio.tx_ts = 5_000_000
    anchor.on_event(RadioEvent.PACKET_SENT, wait + 300)
    # anchor 1 (slot 0) is heard across the wrap: ours is two slots after its RMARKER
    slot_ticks = round(500e-6 * TICK_HZ)
    radio.rx_buf, radio.rx_ts = packet(1, 40, 0, 123), WRAP - 1000
    deadline = anchor.on_event(RadioEvent.PACKET_RECEIVED, wait + 3000)
    assert deadline == wait + 3000 + 500 + 50 and radio.at == []  # the predecessor's slot first
    anchor.on_event(RadioEvent.TIMEOUT, deadline)
    expect = (WRAP - 1000 + 2 * slot_ticks) % WRAP // 512 * 512
    assert radio.at == [expect]
    second = decode_uwb(radio.sent[-1])
    assert isinstance(second, UwbTdoa) and second.hdr.seq == 2
    assert not second.flags & TdoaFlag.TX_TIME  # its TX delay is not known yet
    assert second.flags & TdoaFlag.SYNCED
    assert second.remote_count == 1 and second.remotes[0] == TdoaRemote(1, 40, (WRAP - 1000) % 2**32, 0)
    radio.tx_ts = (expect + 16436) % WRAP
    anchor.on_event(RadioEvent.PACKET_SENT, deadline + 400)
    # anchor 2, the predecessor, is heard: the next packet is loaded at once and carries its time
    radio.rx_buf, radio.rx_ts = packet(2, 7, 1, 999), 10**9
    anchor.on_event(RadioEvent.PACKET_RECEIVED, deadline + 4000)
    assert radio.at[-1] == (10**9 + slot_ticks) // 512 * 512
    third = decode_uwb(radio.sent[-1])
    assert isinstance(third, UwbTdoa) and third.flags & TdoaFlag.TX_TIME
    assert third.tx_time == radio.at[-1] + 16436
    assert [r.anchor for r in third.remotes[:third.remote_count]] == [2, 1]  # most recent first


def test_anchor_skips_a_slot_it_can_no_longer_make() -> None:
    radio = DelayedRadio()
    anchor = TdoaAnchorEngine(radio, TdoaAnchorSettings(pan_id=PAN, address=2, anchor_id=2, slot=1))
    anchor.on_event(RadioEvent.INIT, 0)
    radio.refuse = True
    radio.rx_buf, radio.rx_ts = packet(1, 1, 0, 0), 10**6
    deadline = anchor.on_event(RadioEvent.PACKET_RECEIVED, 100)
    assert anchor.counters["late"] == 1 and radio.sent == [] and radio.rx_on
    assert deadline == 100 + 4000


def test_anchor_refuses_a_radio_without_delayed_transmission_and_bad_slots() -> None:
    with pytest.raises(CoreError):
        TdoaAnchorEngine(FakeRadio(), TdoaAnchorSettings(pan_id=PAN, address=1, anchor_id=1, slot=0))
    for slot, count, us in ((8, 8, 500), (0, 0, 500), (0, 8, 0), (0, 32, 500)):
        with pytest.raises(CoreError):
            TdoaAnchorEngine(DelayedRadio(), TdoaAnchorSettings(pan_id=PAN, address=1, anchor_id=1, slot=slot,
                                                                slot_count=count, slot_us=us))


def test_tag_ignores_other_frames_and_networks() -> None:
    radio = FakeRadio()
    tag = TdoaTagEngine(radio, TdoaTagSettings(pan_id=PAN))
    assert tag.on_event(RadioEvent.INIT, 0) == 0xFFFFFFFFFFFFFFFF and radio.rx_on
    for frame in (b"\x41\x88junk", UwbTdoa(hdr=MacHeader(seq=1, pan_id=0x1234, dst=ADDR_BROADCAST, src=1)).encode()):
        radio.rx_buf = frame
        tag.on_event(RadioEvent.PACKET_RECEIVED, 10)
    assert tag.counters["ignored"] == 2 and tag.anchors() == [] and radio.rx_on


# --- arithmetic


def test_units_convert_exactly() -> None:
    for mm in (0, 1, 4690, 12_345, 65_535):
        exact = Fraction(mm, 1000) / C_AIR * TICK_HZ * 1024
        assert abs(lib.tdoa_mm_to_ticks_q(mm) - exact) <= Fraction(1, 2)
    for q in (0, 1, -1, 1024, -4_801_234, 1 << 26, -(1 << 26)):
        exact = Fraction(q, 1024) / TICK_HZ * C_AIR * 10**6
        assert abs(lib.tdoa_ticks_q_to_um(q) - exact) <= Fraction(1, 2)
    assert lib.tdoa_interval32(5, 2**32 - 3) == 8


@pytest.mark.parametrize("ppm", [-40.0, -20.0, -0.5, 0.0, 3.3, 20.0, 40.0])
def test_clock_skew_is_learned_exactly_and_applied_to_a_thousandth_of_a_tick(ppm: float) -> None:
    c = ffi.new("struct tdoa_clock *")
    remote = 255_591_424  # a 4 ms cycle
    local = round(remote * (1 + Fraction(ppm) / 10**6))
    results = [lib.tdoa_clock_update(c, remote, local, 64) for _ in range(3)]
    assert results == [lib.TDOA_CLOCK_LEARNING, lib.TDOA_CLOCK_GOOD, lib.TDOA_CLOCK_GOOD]
    assert abs(lib.tdoa_clock_skew_ppb(c) - Fraction(local - remote, remote) * 10**9) <= Fraction(1, 2)
    x = 3_000_000 << 10  # a 47 us interval, Q10
    exact = x * local / Fraction(remote)
    assert abs(lib.tdoa_clock_to_local_q(c, x) - exact) <= 4


def test_clock_outliers_spend_the_bucket_and_impossible_skews_restart() -> None:
    c = ffi.new("struct tdoa_clock *")
    r = 255_591_424
    for _ in range(6):
        lib.tdoa_clock_update(c, r, r + 2555, 64)  # +10 ppm
    assert c.bucket == 4
    for _ in range(4):
        assert lib.tdoa_clock_update(c, r, r + 2555 + 500, 64) == lib.TDOA_CLOCK_OUTLIER
    assert lib.tdoa_clock_update(c, r, r + 2555 + 500, 64) == lib.TDOA_CLOCK_LEARNING  # bucket empty: restart
    assert c.samples == 1
    assert lib.tdoa_clock_update(c, r, r + r // 1000, 64) == lib.TDOA_CLOCK_LEARNING  # 1000 ppm: not a crystal
    assert c.samples == 0
    assert lib.tdoa_clock_update(c, 0, 5, 64) == lib.TDOA_CLOCK_LEARNING
    assert lib.tdoa_clock_update(c, 1 << 34, 1 << 34, 64) == lib.TDOA_CLOCK_LEARNING and c.samples == 0


# --- the table and its pages


def test_pages_latch_the_means_of_the_fresh_pairs() -> None:
    tag = TdoaTagEngine(FakeRadio(), TdoaTagSettings(pan_id=PAN))
    for k in range(6):  # pairs (1,2) .. (6,7)
        tag.table_add(k + 1, k + 2, 1000 * (k + 1), 1000)
        tag.table_add(k + 1, k + 2, 1000 * (k + 1) + 1000, 3000)
    tag.table_add(9, 8, 250_400, 2000)  # stored as (8, 9), negated
    page0 = decode_app(tag.handle_app(AppPoll(what=PollKind.TDOA, page=0).encode(), 10_000))
    assert isinstance(page0, AppTdoa) and page0.fresh_total == 7 and page0.page == 0
    e = page0.entries[0]
    assert (e.anchor_a, e.anchor_b, e.tdoa_mm, e.count, e.age_ms) == (1, 2, 2, 2, 8)
    page1 = decode_app(tag.handle_app(AppPoll(what=PollKind.TDOA, page=1).encode(), 11_000))
    assert isinstance(page1, AppTdoa) and page1.latch == page0.latch
    last = page1.entries[2]
    assert (last.anchor_a, last.anchor_b, last.tdoa_mm, last.count, last.age_ms) == (8, 9, -250, 1, 9)
    beyond = decode_app(tag.handle_app(AppPoll(what=PollKind.TDOA, page=2).encode(), 11_000))
    assert isinstance(beyond, AppError) and beyond.code == lib.UWBLOC_ERR_RANGE
    again = decode_app(tag.handle_app(AppPoll(what=PollKind.TDOA, page=0).encode(), 12_000))
    assert isinstance(again, AppTdoa) and again.fresh_total == 0 and again.latch == (page0.latch + 1) % 256
    other = decode_app(tag.handle_app(AppPoll(what=PollKind.DISTANCES, page=0).encode(), 12_000))
    assert isinstance(other, AppError)


def test_a_full_table_gives_way_to_new_pairs_oldest_first() -> None:
    tag = TdoaTagEngine(FakeRadio(), TdoaTagSettings(pan_id=PAN))
    for k in range(16):
        tag.table_add(100, k, k, 1000 + k)
    tag.handle_app(AppPoll(what=PollKind.TDOA, page=0).encode(), 5000)
    tag.table_add(100, 50, 7, 6000)  # replaces the pair measured least recently, (0, 100)
    table = tag.ctx.table
    pairs = {(table.pair[i].a, table.pair[i].b) for i in range(16)}
    assert (0, 100) not in pairs and (50, 100) in pairs and table.count.evicted_unread == 0
    tag.table_add(100, 51, 7, 6001)  # (1, 100) goes; so would unread data, counted
    tag.table_add(100, 52, 7, 6002)
    tag.table_add(100, 50, 7, 6003)
    assert table.count.evicted_unread == 0
    with pytest.raises(CoreError):
        tag.table_add(5, 5, 0, 7000)


def test_with_receive_noise_the_tdoa_noise_is_three_receive_errors() -> None:
    # 17.5 ticks per receive stamp: the simulator's default (5 cm per DS-TWR range)
    noise = 17.5
    room = Room(seed=31, noise_ticks=noise)
    tag = room.tag((2.5, 2.0, 1.3))
    room.run(3.0)
    singles_m = noise * C_AIR / TICK_HZ * math.sqrt(3)  # tag: two stamps, anchor: one
    errs = [s.error_m * math.sqrt(s.count) for s in tag.samples]
    std = math.sqrt(sum(e * e for e in errs) / len(errs))
    c = tag.engine.counters
    print(f"receive noise {noise} ticks: TDoA std {std * 100:.1f} cm (expected {singles_m * 100:.1f}), "
          f"clock outliers {c['clock_outliers']} of {c['frames']} packets")
    assert std == pytest.approx(singles_m, rel=0.15)
    assert c["clock_outliers"] < 0.002 * c["frames"] and c["restarts"] == 0
