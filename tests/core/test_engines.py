"""The tag and anchor engines of the C core, through cffi, over a small ideal air."""
from __future__ import annotations

import pytest

from uwbloc.core.engines import AnchorEngine, AnchorSettings, RadioEvent, TagEngine, TagSettings
from uwbloc.protocol import DistFlag, MacHeader, UwbAnswer, UwbPing, UwbReport, anchor_address, decode_uwb, tag_address

from .air import Air, Port, FakeRadio
from .exchange import Clock

PAN = 0xDECA
TAG = tag_address(0)


def arena(anchor_positions: dict[int, float], tag_clock: Clock = Clock(),
          **tag_kw: int) -> tuple[Air, Port, dict[int, Port]]:
    air = Air()
    tag = air.port(0.0, tag_clock)
    tag.engine = TagEngine(tag, TagSettings(pan_id=PAN, address=TAG, anchor_ids=tuple(anchor_positions),
                                            follow_room=False, **tag_kw))
    anchors = {}
    for i, (aid, x) in enumerate(anchor_positions.items()):
        p = air.port(x, Clock(offset_ticks=1_000_003 * (i + 1) ** 3, drift_ppm=(-1) ** i * 10.0))
        p.engine = AnchorEngine(p, AnchorSettings(pan_id=PAN, anchor_id=aid))
        p.deliver(RadioEvent.INIT)
        anchors[aid] = p
    tag.deliver(RadioEvent.INIT)
    return air, tag, anchors


def test_ranging_one_anchor_gives_its_distance() -> None:
    air, tag, _ = arena({1: 4.5}, Clock(offset_ticks=77, drift_ppm=-10.0))
    air.run_until(0.05)
    (e,) = tag.engine.entries()
    assert e.anchor_id == 1 and e.rangings > 10 and e.failures == 0
    assert abs(e.value_mm - 4500) <= 5
    assert e.flags & DistFlag.VALID and e.flags & DistFlag.FRESH


def test_round_robin_over_anchors() -> None:
    positions = {1: 1.0, 2: 2.5, 3: 7.25, 5: 12.0}
    air, tag, anchors = arena(positions)
    air.run_until(0.1)
    entries = tag.engine.entries()
    assert [e.anchor_id for e in entries] == [1, 2, 3, 5]
    for e in entries:
        assert abs(e.value_mm - positions[e.anchor_id] * 1000) <= 5
    counts = [e.rangings for e in entries]
    assert max(counts) - min(counts) <= 1  # turns are fair
    assert all(a.engine.counters["reports"] >= counts[0] - 1 for a in anchors.values())


def test_absent_anchor_times_out_to_a_failed_reading() -> None:
    air, tag, _ = arena({1: 3.0})
    air.ports = [p for p in air.ports if p is tag]  # anchor 1 switched off
    air.run_until(0.05)
    (e,) = tag.engine.entries()
    assert e.failures == e.rangings > 5
    assert e.value_mm == 0 and not e.flags & DistFlag.VALID and e.flags & DistFlag.REPLACED


def test_lost_reports_keep_the_last_value() -> None:
    air, tag, _ = arena({1: 6.0})
    air.run_until(0.02)
    good = tag.engine.entries()[0]
    assert abs(good.value_mm - 6000) <= 5
    air.drop = lambda frame, port: port is tag and decode_uwb(frame).ID == UwbReport.ID
    air.run_until(0.05)
    e = tag.engine.entries()[0]
    assert e.failures > 5 and e.value_mm == good.value_mm
    assert e.flags & DistFlag.REPLACED and e.flags & DistFlag.VALID
    air.drop = lambda frame, port: False
    air.run_until(0.06)
    e = tag.engine.entries()[0]
    assert not e.flags & DistFlag.REPLACED and abs(e.value_mm - 6000) <= 5


class ScriptedRadio(FakeRadio):
    """A radio whose frames and timestamps the test sets by hand."""


def hdr(seq: int, dst: int, src: int, pan: int = PAN) -> MacHeader:
    return MacHeader(seq=seq, pan_id=pan, dst=dst, src=src)


def test_tag_ignores_foreign_and_out_of_sequence_frames() -> None:
    radio = ScriptedRadio()
    tag = TagEngine(radio, TagSettings(pan_id=PAN, address=TAG, anchor_ids=(4,), ranging_gap_us=0, follow_room=False))
    tag.on_event(RadioEvent.INIT, 0)
    ping = decode_uwb(radio.sent[-1])
    a4, a5 = anchor_address(4), anchor_address(5)
    assert isinstance(ping, UwbPing) and ping.hdr.dst == a4 and ping.hdr.src == TAG
    seq = ping.hdr.seq
    radio.tx_ts = 1000
    tag.on_event(RadioEvent.PACKET_SENT, 200)
    for bad in (hdr(seq + 1, TAG, a4), hdr(seq, TAG + 1, a4), hdr(seq, TAG, a5), hdr(seq, TAG, 4),
                hdr(seq, TAG, a4, pan=0x1234)):
        radio.rx_buf = UwbAnswer(hdr=bad).encode()
        starts = radio.rx_starts
        tag.on_event(RadioEvent.PACKET_RECEIVED, 300)
        assert len(radio.sent) == 1 and radio.rx_starts == starts + 1  # ignored, listening again
    radio.rx_buf = b"\x41\x88garbage"
    tag.on_event(RadioEvent.PACKET_RECEIVED, 310)
    assert len(radio.sent) == 1
    radio.rx_buf, radio.rx_ts = UwbAnswer(hdr=hdr(seq, TAG, a4)).encode(), 1000 + 2 * 100 + 30_000
    tag.on_event(RadioEvent.PACKET_RECEIVED, 400)
    assert len(radio.sent) == 2  # FINAL out
    radio.tx_ts = 1000 + 200 + 30_000 + 40_000
    tag.on_event(RadioEvent.PACKET_SENT, 600)
    radio.rx_buf = UwbReport(hdr=hdr(seq - 1, TAG, a4), treply1=30_000, tround2=40_200).encode()
    tag.on_event(RadioEvent.PACKET_RECEIVED, 700)
    assert tag.entries()[0].rangings == 0  # the stale REPORT was not used
    radio.rx_buf = UwbReport(hdr=hdr(seq, TAG, a4), treply1=30_000, tround2=40_200).encode()
    tag.on_event(RadioEvent.PACKET_RECEIVED, 800)
    e = tag.entries()[0]
    assert e.rangings == 1 and e.failures == 0
    assert e.value_mm == round(100 * 299_702_547 * 1000 / 63_897_600_000)


@pytest.mark.parametrize("stage", ["answer", "report"])
def test_tag_timeout_at_each_stage_is_a_failed_reading(stage: str) -> None:
    radio = ScriptedRadio()
    tag = TagEngine(radio, TagSettings(pan_id=PAN, address=TAG, anchor_ids=(2,), reply_timeout_us=1000,
                                       ranging_gap_us=100, follow_room=False))
    tag.on_event(RadioEvent.INIT, 0)
    seq = decode_uwb(radio.sent[-1]).hdr.seq
    deadline = tag.on_event(RadioEvent.PACKET_SENT, 150)
    assert deadline == 1150
    if stage == "report":
        radio.rx_buf = UwbAnswer(hdr=hdr(seq, TAG, anchor_address(2))).encode()
        tag.on_event(RadioEvent.PACKET_RECEIVED, 500)
        deadline = tag.on_event(RadioEvent.PACKET_SENT, 700)
    assert tag.on_event(RadioEvent.TIMEOUT, deadline - 1) == deadline  # early wake-up: keep waiting
    nxt = tag.on_event(RadioEvent.TIMEOUT, deadline)
    assert nxt == deadline + 100  # the gap before the next ranging
    e = tag.entries()[0]
    assert (e.rangings, e.failures, e.value_mm) == (1, 1, 0)
    assert tag.last_result[2] == -11  # UWBLOC_ERR_TIMEOUT


def test_anchor_answers_only_its_own_pings_and_reports_its_intervals() -> None:
    radio = ScriptedRadio()
    anchor = AnchorEngine(radio, AnchorSettings(pan_id=PAN, anchor_id=3))
    a3 = anchor_address(3)
    anchor.on_event(RadioEvent.INIT, 0)
    for dst in (anchor_address(4), 3):  # another anchor's address; the bare id is no address
        radio.rx_buf = UwbPing(hdr=hdr(9, dst, TAG)).encode()
        anchor.on_event(RadioEvent.PACKET_RECEIVED, 10)
    assert radio.sent == [] and anchor.counters["ignored"] == 2
    radio.rx_buf, radio.rx_ts = UwbPing(hdr=hdr(9, a3, TAG)).encode(), (1 << 40) - 50
    anchor.on_event(RadioEvent.PACKET_RECEIVED, 20)
    answer = decode_uwb(radio.sent[-1])
    assert isinstance(answer, UwbAnswer) and (answer.hdr.dst, answer.hdr.src, answer.hdr.seq) == (TAG, a3, 9)
    radio.tx_ts = 100  # across the 40-bit wrap
    anchor.on_event(RadioEvent.PACKET_SENT, 300)
    radio.rx_buf = UwbPing(hdr=hdr(8, a3, TAG)).encode()[:9] + bytes([3])  # a FINAL of another exchange
    anchor.on_event(RadioEvent.PACKET_RECEIVED, 400)
    assert len(radio.sent) == 1
    from uwbloc.protocol import UwbFinal
    radio.rx_buf, radio.rx_ts = UwbFinal(hdr=hdr(9, a3, TAG)).encode(), 100 + 77_000
    anchor.on_event(RadioEvent.PACKET_RECEIVED, 500)
    report = decode_uwb(radio.sent[-1])
    assert isinstance(report, UwbReport)
    assert report.treply1 == 150 and report.tround2 == 77_000
    anchor.on_event(RadioEvent.PACKET_SENT, 700)
    assert anchor.counters["reports"] == 1


def test_anchor_gives_up_on_a_missing_final() -> None:
    radio = ScriptedRadio()
    anchor = AnchorEngine(radio, AnchorSettings(pan_id=PAN, anchor_id=3, final_timeout_us=500))
    anchor.on_event(RadioEvent.INIT, 0)
    radio.rx_buf = UwbPing(hdr=hdr(1, anchor_address(3), TAG)).encode()
    deadline = anchor.on_event(RadioEvent.PACKET_RECEIVED, 1000)
    assert deadline == 1500
    anchor.on_event(RadioEvent.PACKET_SENT, 1200)
    assert anchor.on_event(RadioEvent.TIMEOUT, 1500) == 0xFFFFFFFFFFFFFFFF
    assert anchor.counters["timeouts"] == 1


# --- radio faults (one SPI glitch must not leave an engine deaf)

def test_anchor_survives_a_receiver_that_refuses_to_start() -> None:
    """A failed rx_start is noticed and retried: before, the anchor stayed deaf until reset."""
    from uwbloc.protocol import PARAM_RADIO_RETRY_US
    air, tag, anchors = arena({0: 2.0})
    air.run_until(0.01)
    before = tag.engine.entries()[0].rangings - tag.engine.entries()[0].failures
    anchor = anchors[0]
    anchor.fail["rx_start"] = 3  # the next three starts of the receiver fail (after its next REPORT)
    air.run_until(0.03)
    assert anchor.engine.counters["radio_errors"] == 3
    e = tag.engine.entries()[0]
    assert e.rangings - e.failures > before + 5  # it answers again
    assert abs(e.value_mm - 2000) <= 5
    # each failure cost one retry interval, then the receiver started
    starts = [op for op in anchor.ops if op.startswith("rx_start")]
    first = starts.index("rx_start failed")
    assert starts[first:first + 4] == ["rx_start failed"] * 3 + ["rx_start"]
    assert PARAM_RADIO_RETRY_US <= 5000


@pytest.mark.parametrize("op", ["trx_off", "rx_timestamp", "tx_timestamp", "tx_start"])
def test_anchor_recovers_from_a_failed_op(op: str) -> None:
    air, tag, anchors = arena({7: 3.0})
    air.run_until(0.01)
    anchors[7].fail[op] = 1
    air.run_until(0.03)
    e = tag.engine.entries()[0]
    assert anchors[7].engine.counters["radio_errors"] >= 1
    assert abs(e.value_mm - 3000) <= 5 and e.flags & DistFlag.FRESH  # ranging goes on


@pytest.mark.parametrize("op", ["tx_timestamp", "rx_timestamp", "tx_start"])
def test_tag_turns_a_failed_op_into_one_failed_reading(op: str) -> None:
    air, tag, _ = arena({0: 1.0, 255: 4.0})
    air.run_until(0.01)
    tag.fail[op] = 1
    air.run_until(0.03)
    entries = tag.engine.entries()
    assert 1 <= sum(e.failures for e in entries) <= 2
    assert [e.anchor_id for e in entries] == [0, 255]
    assert abs(entries[0].value_mm - 1000) <= 5 and abs(entries[1].value_mm - 4000) <= 5


def test_tag_whose_receiver_will_not_restart_gives_the_exchange_up() -> None:
    radio = ScriptedRadio()
    tag = TagEngine(radio, TagSettings(pan_id=PAN, address=TAG, anchor_ids=(0,), reply_timeout_us=1000,
                                       ranging_gap_us=100, follow_room=False))
    tag.on_event(RadioEvent.INIT, 0)
    seq = decode_uwb(radio.sent[-1]).hdr.seq
    tag.on_event(RadioEvent.PACKET_SENT, 150)
    radio.rx_buf = UwbAnswer(hdr=hdr(seq, TAG, anchor_address(9))).encode()  # someone else's
    radio.fail["rx_start"] = 1
    nxt = tag.on_event(RadioEvent.PACKET_RECEIVED, 300)
    assert nxt == 400  # failed now, not at the deadline: the next ranging after the gap
    e = tag.entries()[0]
    assert (e.rangings, e.failures) == (1, 1) and tag.last_result[2] == -10  # UWBLOC_ERR_RADIO
    assert tag.on_event(RadioEvent.TIMEOUT, 400) > 400 and len(radio.sent) == 2  # the next PING


def test_missed_final_switches_the_receiver_off_before_listening_again() -> None:
    radio = ScriptedRadio()
    anchor = AnchorEngine(radio, AnchorSettings(pan_id=PAN, anchor_id=3, final_timeout_us=500))
    anchor.on_event(RadioEvent.INIT, 0)
    radio.rx_buf = UwbPing(hdr=hdr(1, anchor_address(3), TAG)).encode()
    anchor.on_event(RadioEvent.PACKET_RECEIVED, 1000)
    anchor.on_event(RadioEvent.PACKET_SENT, 1200)  # the receiver is on, waiting for FINAL
    radio.ops.clear()
    anchor.on_event(RadioEvent.TIMEOUT, 1500)
    assert radio.ops == ["trx_off", "rx_start"]
