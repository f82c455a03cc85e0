"""Golden vectors (from the independent struct-based encoder) against the Python and C codecs."""
from __future__ import annotations

from typing import Any

import pytest

import uwbloc.protocol as proto
from uwbloc.protocol import ErrorCode, ProtocolError

from .proto_helpers import c_fill, c_values, from_dataclass, golden, to_dataclass

CASES = [(m, i) for m in golden()["messages"] for i in range(len(m["vectors"]))]
IDS = [f"{m['name']}-{i}-{m['vectors'][i]['kind']}" for m, i in CASES]


def test_every_message_has_vectors(gold: dict[str, Any]) -> None:
    names = {m["name"] for m in gold["messages"]}
    assert {cls.NAME for link in proto.MESSAGES.values() for cls in link.values()} == names
    assert gold["spec_hash"] == f"0x{proto.SPEC_HASH:08x}" and gold["proto_version"] == proto.PROTO_VERSION


@pytest.mark.parametrize(("msg", "i"), CASES, ids=IDS)
def test_python_matches_golden(msg: dict[str, Any], i: int) -> None:
    cls = getattr(proto, msg["class"])
    vec = msg["vectors"][i]
    data = bytes.fromhex(vec["hex"])
    obj = to_dataclass(cls, vec["values"])
    assert len(data) == cls.SIZE == msg["size"]
    assert cls.ID == msg["id"] and f"0x{cls.FINGERPRINT:08x}" == msg["fingerprint"]
    assert cls.CRC_EXTRA == msg["crc_extra"]
    assert obj.encode() == data
    assert cls.decode(data) == obj
    assert from_dataclass(cls.decode(bytearray(data))) == vec["values"]
    assert getattr(proto, f"decode_{cls.LINK}")(memoryview(data)) == obj


@pytest.mark.parametrize(("msg", "i"), CASES, ids=IDS)
def test_c_matches_golden(core: Any, msg: dict[str, Any], i: int) -> None:
    ffi, lib = core
    name, vec = msg["name"], msg["vectors"][i]
    cls = getattr(proto, msg["class"])
    data = bytes.fromhex(vec["hex"])
    M = name.upper()
    assert getattr(lib, f"PROTO_{M}_SIZE") == msg["size"]
    assert getattr(lib, f"PROTO_{M}_ID") == msg["id"]
    assert f"0x{getattr(lib, f'PROTO_{M}_FINGERPRINT'):08x}" == msg["fingerprint"]
    assert getattr(lib, f"PROTO_{M}_CRC_EXTRA") == msg["crc_extra"]
    # C encodes the golden values to the golden bytes ...
    m = ffi.new(f"struct proto_{name} *")
    c_fill(m, vec["values"])
    buf = ffi.new("uint8_t[]", 128)  # room for the largest UWB frame (125 bytes)
    assert getattr(lib, f"proto_{name}_encode")(m, buf, 128) == len(data)
    assert bytes(ffi.buffer(buf, len(data))) == data
    # ... decodes what Python encoded ...
    py_bytes = to_dataclass(cls, vec["values"]).encode()
    out = ffi.new(f"struct proto_{name} *")
    assert getattr(lib, f"proto_{name}_decode")(out, py_bytes, len(py_bytes)) == 0
    assert c_values(out, cls) == vec["values"]
    # ... and Python decodes what C encoded.
    assert from_dataclass(cls.decode(bytes(ffi.buffer(buf, len(data))))) == vec["values"]
    link = cls.LINK
    assert getattr(lib, f"proto_{link}_peek_type")(data, len(data)) == cls.ID
    assert getattr(lib, f"proto_{link}_message_size")(cls.ID) == cls.SIZE
    assert getattr(lib, f"proto_{link}_crc_extra")(cls.ID) == cls.CRC_EXTRA


@pytest.mark.parametrize("msg", golden()["messages"], ids=[m["name"] for m in golden()["messages"]])
def test_c_encode_and_decode_errors(core: Any, msg: dict[str, Any]) -> None:
    ffi, lib = core
    name, size = msg["name"], msg["size"]
    enc, dec = getattr(lib, f"proto_{name}_encode"), getattr(lib, f"proto_{name}_decode")
    m = ffi.new(f"struct proto_{name} *")
    c_fill(m, msg["vectors"][0]["values"])
    buf = ffi.new("uint8_t[]", size)
    assert enc(m, buf, size - 1) == lib.UWBLOC_ERR_NOSPACE
    assert enc(ffi.NULL, buf, size) == lib.UWBLOC_ERR_ARG
    assert enc(m, ffi.NULL, size) == lib.UWBLOC_ERR_ARG
    assert enc(m, buf, size) == size
    data = bytes(ffi.buffer(buf, size))
    assert dec(ffi.NULL, data, size) == lib.UWBLOC_ERR_ARG
    assert dec(m, ffi.NULL, size) == lib.UWBLOC_ERR_ARG
    assert dec(m, data + b"\0", size + 1) == lib.UWBLOC_ERR_LONG
    assert dec(m, data, size - 1) == lib.UWBLOC_ERR_SHORT
    # A failed decode leaves the caller's struct alone.
    before = bytes(ffi.buffer(m))
    other = bytearray(data)
    other[_type_offset(msg)] ^= 0xFF
    assert dec(m, bytes(other), size) == lib.UWBLOC_ERR_TYPE
    assert bytes(ffi.buffer(m)) == before


def _type_offset(msg: dict[str, Any]) -> int:
    return int(getattr(proto, msg["class"]).TYPE_OFFSET)


def test_c_peek_and_tables(core: Any) -> None:
    ffi, lib = core
    ping = proto.UwbPing(proto.MacHeader(seq=7, pan_id=proto.PAN_ID, dst=3, src=0x101)).encode()
    h = ffi.new("struct proto_mac_header *")
    assert lib.proto_uwb_peek_header(h, ping, len(ping)) == 0
    assert (h.seq, h.pan_id, h.dst, h.src) == (7, 0xDECA, 3, 0x101)
    assert lib.proto_uwb_peek_header(h, ping, 8) == lib.UWBLOC_ERR_SHORT
    assert lib.proto_uwb_peek_header(h, b"\x41\x89" + ping[2:], len(ping)) == lib.UWBLOC_ERR_RANGE
    assert lib.proto_uwb_peek_type(ping, 9) == lib.UWBLOC_ERR_SHORT
    assert lib.proto_app_peek_type(b"", 0) == lib.UWBLOC_ERR_SHORT
    assert lib.proto_uwb_peek_type(ffi.NULL, 10) == lib.UWBLOC_ERR_ARG
    for link, classes in proto.MESSAGES.items():
        for t in range(256):
            size = getattr(lib, f"proto_{link}_message_size")(t)
            extra = getattr(lib, f"proto_{link}_crc_extra")(t)
            cls = classes.get(t)
            assert (size, extra) == ((cls.SIZE, cls.CRC_EXTRA) if cls else (lib.UWBLOC_ERR_TYPE,) * 2)


def test_c_constants_match_python(core: Any) -> None:
    ffi, lib = core
    assert lib.PROTO_VERSION == proto.PROTO_VERSION and lib.PROTO_SPEC_HASH == proto.SPEC_HASH
    for name in ("TICK_HZ", "TIMESTAMP_BITS", "SPEED_OF_LIGHT_MPS", "MAX_ANCHORS", "DISTANCES_PER_PAGE",
                 "STATS_PER_PAGE", "PAN_ID", "ADDR_BROADCAST", "ADDR_BASE_STATION", "ADDR_TAG_BASE",
                 "FRAME_CONTROL_DATA"):
        assert getattr(lib, f"PROTO_{name}") == getattr(proto, name), name
    for e in ErrorCode:
        assert getattr(lib, "UWBLOC_OK" if e.name == "OK" else f"UWBLOC_ERR_{e.name}") == e.value
    for enum in (proto.UwbType, proto.AppType, proto.PollKind, proto.SerialType, proto.BaseState):
        prefix = "PROTO_" + "".join("_" + c if c.isupper() else c.upper() for c in enum.__name__).lstrip("_") + "_"
        for v in enum:
            assert getattr(lib, prefix + v.name) == v.value
            assert getattr(lib, prefix.lower() + "is_valid")(v.value) == 1
        assert getattr(lib, prefix.lower() + "is_valid")(999) == 0
    for f in proto.DistFlag:
        assert getattr(lib, f"PROTO_DIST_FLAG_{f.name}") == f.value
    assert lib.PROTO_DIST_FLAG_ALL == proto.DIST_FLAG_ALL == 0x1F
    assert lib.PROTO_APP_MAX_SIZE == 30 and lib.PROTO_APP_LARGEST_SIZE <= 30
    assert lib.PROTO_UWB_HEADER_SIZE == lib.PROTO_MAC_HEADER_SIZE == 9
    assert lib.PROTO_UWB_REPORT_OFFSET_TREPLY1 == 10 and lib.PROTO_APP_DISTANCES_OFFSET_ENTRIES == 6


def test_python_errors_are_protocol_errors() -> None:
    with pytest.raises(ProtocolError) as e:
        proto.AppPoll.decode(b"")
    assert e.value.code is ErrorCode.SHORT and isinstance(e.value, ValueError)
    cases: list[tuple[Any, ErrorCode]] = [
        (lambda: proto.AppPoll.decode(b"\x02\x01\x00\x00"), ErrorCode.TYPE),
        (lambda: proto.AppPoll.decode(b"\x01\x01\x00"), ErrorCode.SHORT),
        (lambda: proto.AppPoll.decode(b"\x01\x01\x00\x00\x00"), ErrorCode.LONG),
        (lambda: proto.AppPoll.decode(b"\x01\x09\x00\x00"), ErrorCode.RANGE),
        (lambda: proto.AppPoll.decode("\x01\x01\x00\x00"), ErrorCode.ARG),
        (lambda: proto.AppPoll(what=9).encode(), ErrorCode.RANGE),
        (lambda: proto.AppPoll(page=256).encode(), ErrorCode.RANGE),
        (lambda: proto.AppPoll(page=-1).encode(), ErrorCode.RANGE),
        (lambda: proto.AppPoll(page="1").encode(), ErrorCode.ARG),  # type: ignore[arg-type]
        (lambda: proto.AppPoll(page=1.0).encode(), ErrorCode.ARG),  # type: ignore[arg-type]
        (lambda: proto.AppPoll(page=True).encode(), ErrorCode.ARG),
        (lambda: proto.AppConfigSet(anchor_count=0).encode(), ErrorCode.RANGE),
        (lambda: proto.AppConfigSet(anchor_count=1, anchor_ids=(1, 2)).encode(), ErrorCode.ARG),
        (lambda: proto.AppConfigSet(anchor_count=1, rho_permille=1001).encode(), ErrorCode.RANGE),
        (lambda: proto.AppDistances(entries=(proto.DistanceEntry(flags=0x20),) * 6).encode(), ErrorCode.RANGE),
        (lambda: proto.AppDistances(entries=(1,) * 6).encode(), ErrorCode.ARG),  # type: ignore[arg-type]
        (lambda: proto.AppAttitude(roll_deg=1e39).encode(), ErrorCode.RANGE),
        (lambda: proto.AppAttitude(roll_deg="x").encode(), ErrorCode.ARG),  # type: ignore[arg-type]
        (lambda: proto.UwbPing(hdr=None).encode(), ErrorCode.ARG),  # type: ignore[arg-type]
        (lambda: proto.UwbReport(treply1=1 << 64).encode(), ErrorCode.RANGE),
        (lambda: proto.decode_uwb(b"\x41\x88" + bytes(7) + b"\x63"), ErrorCode.TYPE),
        (lambda: proto.decode_uwb(bytes(9)), ErrorCode.SHORT),
        (lambda: proto.decode_uwb(b"\x41\x89" + bytes(7) + b"\x01" + bytes(6)), ErrorCode.RANGE),
        (lambda: proto.decode_serial(None), ErrorCode.ARG),  # type: ignore[arg-type]
    ]
    for fn, code in cases:
        with pytest.raises(ProtocolError) as e:
            fn()
        assert e.value.code is code


def test_python_accepts_what_the_fields_hold() -> None:
    att = proto.AppAttitude(seq=1, roll_deg=float("nan"), pitch_deg=float("inf"), yaw_deg=-0.0)
    back = proto.AppAttitude.decode(att.encode())
    assert back.roll_deg != back.roll_deg and back.pitch_deg == float("inf") and str(back.yaw_deg) == "-0.0"
    assert proto.AppPoll(what=1, page=proto.PollKind.STATS).encode() == b"\x01\x01\x03\x00"
    d = proto.AppDistances.decode(proto.AppDistances(entries=(proto.DistanceEntry(flags=3),) * 6).encode())
    assert d.entries[0].flags == proto.DistFlag.VALID | proto.DistFlag.FRESH
    assert isinstance(d.entries[0].flags, proto.DistFlag)
    assert isinstance(proto.AppPoll.decode(b"\x01\x02\x00\x00").what, proto.PollKind)
    # Defaults are valid messages, arrays have their length.
    for link in proto.MESSAGES.values():
        for cls in link.values():
            assert len(cls().encode()) == cls.SIZE
    assert len(proto.AppConfig().anchor_ids) == 16 and len(proto.AppStats().entries) == 2
