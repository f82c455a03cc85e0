"""Serial framing (COBS + CRC-16/CCITT-FALSE with crc_extra) and the 802.15.4 FCS, in Python and
C: golden frames, byte-for-byte agreement, resynchronisation, and counted (never raised) errors."""
from __future__ import annotations

import random
from typing import Any

import crcmod.predefined
import pytest
from cobs import cobs
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import uwbloc.protocol as proto
from uwbloc.protocol import ErrorCode, FrameReader, ProtocolError, encode_frame, fcs_append, fcs_check
from uwbloc.protocol.framing import ENCODED_MAX, FRAME_MAX

from .proto_helpers import golden

FUZZ = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
GOLD = golden()
SERIAL_FRAMES = GOLD["serial_frames"]
STAT_NAMES = ("frames", "garbage", "crc", "truncated", "oversized", "unknown_type")


class CReader:
    """The C receiver fed byte by byte, collecting what it delivers."""

    def __init__(self, core: Any) -> None:
        self.ffi, self.lib = core
        self.rx = self.ffi.new("struct serial_frame_rx *")
        self.lib.serial_frame_rx_init(self.rx)
        self.msg = self.ffi.new("uint8_t[]", 64)
        self.codes: list[int] = []

    def feed(self, data: bytes) -> list[bytes]:
        out = []
        for b in data:
            rc = self.lib.serial_frame_rx_push(self.rx, b, self.msg, 64)
            if rc > 0:
                out.append(bytes(self.ffi.buffer(self.msg, rc)))
            elif rc < 0:
                self.codes.append(rc)
        return out

    def stats(self) -> dict[str, int]:
        return {n: getattr(self.rx.stats, n) for n in STAT_NAMES}


def py_stats(r: FrameReader) -> dict[str, int]:
    return {n: getattr(r.stats, n) for n in STAT_NAMES}


def c_frame(core: Any, msg: bytes, cap: int = 80) -> int | bytes:
    ffi, lib = core
    out = ffi.new("uint8_t[]", max(cap, 1))
    n = lib.serial_frame_encode(msg, len(msg), out, cap)
    return n if n < 0 else bytes(ffi.buffer(out, n))


# --------------------------------------------------------------------------------------------
# CRCs and COBS


def test_crc_check_values(core: Any) -> None:
    ffi, lib = core
    check = GOLD["crc_check"]
    data = bytes.fromhex(check["input"])
    assert f"0x{lib.crc16_kermit(data, len(data)):04x}" == check["kermit"] == "0x2189"
    assert f"0x{lib.crc16_ccitt_false(data, len(data)):04x}" == check["crc-ccitt-false"] == "0x29b1"
    assert proto.crc16_kermit(data) == 0x2189


@FUZZ
@given(st.binary(max_size=300), st.integers(0, 300))
def test_c_crcs_match_crcmod(core: Any, data: bytes, split: int) -> None:
    ffi, lib = core
    kermit, ccitt = crcmod.predefined.mkCrcFun("kermit"), crcmod.predefined.mkCrcFun("crc-ccitt-false")
    assert lib.crc16_kermit(data, len(data)) == kermit(data)
    assert lib.crc16_ccitt_false(data, len(data)) == ccitt(data)
    a, b = data[:split], data[split:]
    assert lib.crc16_ccitt_false_update(lib.crc16_ccitt_false_update(lib.CRC16_CCITT_FALSE_INIT, a, len(a)), b,
                                        len(b)) == ccitt(data)
    assert lib.crc16_kermit_update(lib.crc16_kermit_update(lib.CRC16_KERMIT_INIT, a, len(a)), b, len(b)) == kermit(data)


zero_rich = st.lists(st.sampled_from([0, 0, 1, 0xFF, 0x7F]), max_size=600).map(bytes)
no_zeros = st.binary(min_size=250, max_size=520).map(lambda b: b.replace(b"\0", b"\1"))
cobs_input = st.one_of(st.binary(max_size=600), zero_rich, no_zeros)


@FUZZ
@given(cobs_input)
def test_c_cobs_matches_python_cobs(core: Any, data: bytes) -> None:
    ffi, lib = core
    cap = len(data) + len(data) // 254 + 1
    out = ffi.new("uint8_t[]", cap)
    n = lib.cobs_encode(data, len(data), out, cap)
    enc = cobs.encode(data)
    assert n == len(enc) and bytes(ffi.buffer(out, n)) == enc and b"\0" not in enc
    assert lib.cobs_encode(data, len(data), out, n - 1) == lib.UWBLOC_ERR_NOSPACE
    # Decoding, also in place.
    dec = ffi.new("uint8_t[]", max(len(data), 1))
    assert lib.cobs_decode(enc, len(enc), dec, len(data)) == len(data)
    assert bytes(ffi.buffer(dec, len(data))) == data
    inplace = ffi.new("uint8_t[]", enc)
    assert lib.cobs_decode(inplace, len(enc), inplace, len(enc)) == len(data)
    assert bytes(ffi.buffer(inplace, len(data))) == data
    if data:
        assert lib.cobs_decode(enc, len(enc), dec, len(data) - 1) == lib.UWBLOC_ERR_NOSPACE


@FUZZ
@given(st.one_of(st.binary(max_size=300), cobs_input.map(lambda d: cobs.encode(d)[: len(d) // 2 + 1])))
def test_c_cobs_decode_agrees_on_bad_input(core: Any, data: bytes) -> None:
    ffi, lib = core
    buf = ffi.new("uint8_t[]", max(len(data), 1))
    ffi.memmove(buf, data, len(data))
    out = ffi.new("uint8_t[]", max(len(data), 1))
    n = lib.cobs_decode(buf, len(data), out, len(data))
    try:
        expect = cobs.decode(data)
    except cobs.DecodeError:
        assert n == lib.UWBLOC_ERR_FRAMING
        return
    assert n == len(expect) and bytes(ffi.buffer(out, n)) == expect


def test_cobs_arguments(core: Any) -> None:
    ffi, lib = core
    out = ffi.new("uint8_t[]", 4)
    assert lib.cobs_encode(ffi.NULL, 0, out, 4) == lib.UWBLOC_ERR_ARG
    assert lib.cobs_decode(b"\x01", 1, ffi.NULL, 4) == lib.UWBLOC_ERR_ARG
    assert lib.cobs_encode(b"", 0, out, 0) == lib.UWBLOC_ERR_NOSPACE
    assert lib.cobs_encode(b"", 0, out, 4) == 1 and out[0] == 1
    assert lib.cobs_decode(b"", 0, out, 4) == 0


# --------------------------------------------------------------------------------------------
# Frames


@pytest.mark.parametrize("g", SERIAL_FRAMES, ids=[f"{g['message']}-{g['vector']}" for g in SERIAL_FRAMES])
def test_serial_frames_match_golden(core: Any, g: dict[str, Any]) -> None:
    ffi, lib = core
    msg, frame = bytes.fromhex(g["msg"]), bytes.fromhex(g["frame"])
    cls = proto.MESSAGES["serial"][msg[0]]
    assert encode_frame(msg) == frame == encode_frame(cls.decode(msg))
    assert c_frame(core, msg) == frame
    assert f"0x{lib.serial_frame_crc(msg, len(msg), cls.CRC_EXTRA):04x}" == g["crc"] \
        == f"0x{proto.frame_crc(msg, cls.CRC_EXTRA):04x}"
    assert len(frame) <= FRAME_MAX == lib.SERIAL_FRAME_MAX
    r, c = FrameReader(), CReader(core)
    assert r.feed(frame) == [cls.decode(msg)] and c.feed(frame) == [msg]
    assert FrameReader(decode=False).feed(frame) == [msg]


@pytest.mark.parametrize("g", GOLD["uwb_frames"], ids=[f"{g['message']}-{g['vector']}" for g in GOLD["uwb_frames"]])
def test_uwb_frames_match_golden(core: Any, g: dict[str, Any]) -> None:
    ffi, lib = core
    frame = bytes.fromhex(g["frame"])
    msg = frame[:-2]
    assert fcs_append(msg) == frame and fcs_check(frame)
    assert lib.crc16_kermit(msg, len(msg)).to_bytes(2, "little") == frame[-2:]
    assert lib.crc16_kermit(frame, len(frame)) == 0  # the residue the radio checks for
    proto.decode_uwb(msg)
    for bit in range(0, 8 * len(frame), 5):
        bad = bytearray(frame)
        bad[bit // 8] ^= 1 << (bit % 8)
        assert not fcs_check(bytes(bad))
    assert not fcs_check(b"\x00") and not fcs_check(b"")


def test_encode_frame_refuses_non_messages(core: Any) -> None:
    ffi, lib = core
    status = proto.SerialStatus().encode()
    cases = [(b"", ErrorCode.SHORT), (b"\x55" + status[1:], ErrorCode.TYPE), (status[:-1], ErrorCode.SHORT),
             (status + b"\0", ErrorCode.LONG)]
    for msg, code in cases:
        with pytest.raises(ProtocolError) as e:
            encode_frame(msg)
        assert e.value.code is code
        assert c_frame(core, msg) == code
    for bad in (None, "abc", proto.AppPoll()):
        with pytest.raises(ProtocolError) as e:
            encode_frame(bad)  # type: ignore[arg-type]
        assert e.value.code is ErrorCode.ARG
    out = ffi.new("uint8_t[]", 4)
    assert lib.serial_frame_encode(ffi.NULL, 0, out, 4) == lib.UWBLOC_ERR_ARG
    assert c_frame(core, status, cap=len(encode_frame(status)) - 1) == lib.UWBLOC_ERR_NOSPACE
    assert isinstance(c_frame(core, status, cap=len(encode_frame(status))), bytes)


def _frames() -> list[bytes]:
    return [bytes.fromhex(g["frame"]) for g in SERIAL_FRAMES]


def test_resync_after_garbage_and_cut_frames(core: Any) -> None:
    good = _frames()
    cases = {
        # garbage ending in 0x00 costs nothing; garbage without one costs the next frame
        "garbage+zero": (b"\x13\x37\xff\x42\x00" + good[0] + good[1], [0, 1], "garbage"),
        "cut": (good[0][:5] + good[1] + good[2], [2], None),
        "leading zeros": (b"\x00\x00" + good[3] + b"\x00" + good[4], [3, 4], None),
        "oversized": (b"\x01" * 300 + b"\x00" + good[5], [5], "oversized"),
        "oversized no zero": (b"\x07" * (ENCODED_MAX + 1) + good[6] + good[7], [7], "oversized"),
    }
    for name, (stream, delivered, counter) in cases.items():
        msgs = [bytes.fromhex(SERIAL_FRAMES[i]["msg"]) for i in delivered]
        r, c = FrameReader(decode=False), CReader(core)
        chunks = [stream[i:i + 7] for i in range(0, len(stream), 7)]
        got = [m for ch in chunks for m in r.feed(ch)]
        assert got == msgs, name
        assert c.feed(stream) == msgs, name
        assert py_stats(r) == c.stats(), name
        assert r.stats.frames == len(delivered)
        assert r.stats.dropped == (0 if name == "leading zeros" else 1), name
        if counter:
            assert getattr(r.stats, counter) == 1, name


def test_every_single_bit_flip_is_counted_not_delivered(core: Any) -> None:
    frame = bytes.fromhex(SERIAL_FRAMES[-1]["frame"])
    for bit in range(8 * (len(frame) - 1)):  # every bit but the terminator's
        bad = bytearray(frame)
        bad[bit // 8] ^= 1 << (bit % 8)
        r, c = FrameReader(decode=False), CReader(core)
        assert r.feed(bytes(bad) + b"\x00") == [] and c.feed(bytes(bad) + b"\x00") == []
        assert r.stats.dropped >= 1 and py_stats(r) == c.stats()


def test_other_spec_is_rejected_and_bad_fields_counted(core: Any) -> None:
    msg = proto.SerialStatus(uptime_ms=9).encode()
    crc = proto.frame_crc(msg, proto.SerialStatus.CRC_EXTRA ^ 0x01)  # a peer with another layout
    foreign = cobs.encode(msg + crc.to_bytes(2, "little")) + b"\x00"
    r, c = FrameReader(), CReader(core)
    assert r.feed(foreign) == [] and c.feed(foreign) == []
    assert r.stats.crc == 1 and c.stats()["crc"] == 1 and c.codes == [core[1].UWBLOC_ERR_CRC]
    # Good CRC, but a field out of range: C delivers (its decoder will refuse), Python counts it.
    bad_state = bytearray(msg)
    bad_state[1] = 7
    crc = proto.frame_crc(bytes(bad_state), proto.SerialStatus.CRC_EXTRA)
    frame = cobs.encode(bytes(bad_state) + crc.to_bytes(2, "little")) + b"\x00"
    assert r.feed(frame) == [] and r.stats.invalid == 1
    assert c.feed(frame) == [bytes(bad_state)]
    # Good CRC over the wrong length, and over too little.
    for payload, counter in ((msg + b"\x01", "oversized"), (msg[:3], "truncated"), (msg[:1], "truncated")):
        crc = proto.frame_crc(payload, proto.SerialStatus.CRC_EXTRA)
        frame = cobs.encode(payload + crc.to_bytes(2, "little")) + b"\x00"
        r2, c2 = FrameReader(), CReader(core)
        assert r2.feed(frame) == [] and c2.feed(frame) == []
        assert getattr(r2.stats, counter) == 1 and py_stats(r2) == c2.stats()
    tiny = cobs.encode(b"\x83\x00") + b"\x00"
    r3 = FrameReader()
    r3.feed(tiny)
    assert r3.stats.truncated == 1


def test_c_receiver_arguments(core: Any) -> None:
    ffi, lib = core
    c = CReader(core)
    frame = _frames()[0]
    small = ffi.new("uint8_t[]", 1)
    for b in frame[:-1]:
        assert lib.serial_frame_rx_push(c.rx, b, small, 1) == 0
    assert lib.serial_frame_rx_push(c.rx, 0, small, 0) == lib.UWBLOC_ERR_NOSPACE
    assert lib.serial_frame_rx_push(ffi.NULL, 0, small, 1) == lib.UWBLOC_ERR_ARG
    assert c.feed(frame) == [bytes.fromhex(SERIAL_FRAMES[0]["msg"])]  # state intact afterwards


piece = st.one_of(
    st.sampled_from(_frames()),
    st.sampled_from(_frames()).flatmap(lambda f: st.integers(1, len(f) - 1).map(lambda k: f[:k])),
    st.sampled_from(_frames()).flatmap(lambda f: st.integers(0, 8 * len(f) - 9).map(
        lambda bit: bytes(b ^ (1 << (bit % 8)) if i == bit // 8 else b for i, b in enumerate(f)))),
    st.binary(max_size=20),
    st.integers(ENCODED_MAX - 2, ENCODED_MAX + 3).map(lambda n: b"\x05" * n),
    st.just(b"\x00"),
)


@FUZZ
@given(st.lists(piece, max_size=12), st.randoms(use_true_random=False))
def test_python_and_c_receivers_agree_on_any_stream(core: Any, pieces: list[bytes], rnd: random.Random) -> None:
    stream = b"".join(pieces)
    r, c = FrameReader(decode=False), CReader(core)
    cuts = sorted(rnd.sample(range(len(stream) + 1), min(4, len(stream) + 1)))
    chunks = [stream[a:b] for a, b in zip([0] + cuts, cuts + [len(stream)])]
    got = [m for ch in chunks for m in r.feed(ch)]
    assert got == c.feed(stream)
    assert py_stats(r) == c.stats()
    # Every delivered message is one that was sent, and decodes.
    sent = {bytes.fromhex(g["msg"]) for g in SERIAL_FRAMES}
    assert all(m in sent for m in got)
    assert FrameReader().feed(stream) == [proto.decode_serial(m) for m in got]
