"""Random, truncated, extended and bit-flipped inputs: Python raises exactly ProtocolError,
C returns exactly the defined negative codes, and both agree on the code and the values."""
from __future__ import annotations

import dataclasses
import math
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import uwbloc.protocol as proto
from uwbloc.protocol import ErrorCode, ProtocolError

from .proto_helpers import SPEC, c_decode, c_decode_link, c_fill, from_dataclass, golden, py_decode, same_values

from uwbloc_gen import model  # noqa: E402  (path set up by proto_helpers)

SPEC_MODEL = model.load(str(SPEC))
CLASSES = [cls for link in proto.MESSAGES.values() for cls in link.values()]
GOLDEN = [bytes.fromhex(v["hex"]) for m in golden()["messages"] for v in m["vectors"]]
DECODE_CODES = {0, ErrorCode.SHORT, ErrorCode.LONG, ErrorCode.TYPE, ErrorCode.RANGE}
FUZZ = settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def mutated(draw: Any) -> bytes:
    data = bytearray(draw(st.sampled_from(GOLDEN)))
    how = draw(st.sampled_from(["cut", "extend", "flip", "type", "raw"]))
    if how == "cut":
        return bytes(data[: draw(st.integers(0, len(data) - 1))])
    if how == "extend":
        return bytes(data) + draw(st.binary(min_size=1, max_size=8))
    if how == "flip":
        for pos in draw(st.lists(st.integers(0, 8 * len(data) - 1), min_size=1, max_size=4)):
            data[pos // 8] ^= 1 << (pos % 8)
        return bytes(data)
    if how == "type":
        data[draw(st.sampled_from([0, 9])) % len(data)] = draw(st.integers(0, 255))
        return bytes(data)
    return draw(st.binary(max_size=40))


inputs = st.one_of(st.binary(max_size=40), mutated())


@FUZZ
@given(inputs)
def test_every_decoder_agrees_on_any_bytes(core: Any, data: bytes) -> None:
    ffi, lib = core
    for cls in CLASSES:
        py = py_decode(cls.decode, data, ProtocolError)
        c = c_decode(ffi, lib, cls.NAME, cls, data)
        assert py[0] in DECODE_CODES and c[0] == py[0], (cls.NAME, data.hex(), py, c)
        assert same_values(py[1], c[1])
        if py[0] == 0:
            obj = cls.decode(data)
            if not any(isinstance(v, float) and math.isnan(v) for v in _leaves(py[1])):
                assert obj.encode() == data  # decode accepts only what encode can produce


@FUZZ
@given(inputs)
def test_link_dispatch_agrees(core: Any, data: bytes) -> None:
    ffi, lib = core
    for link, classes in proto.MESSAGES.items():
        py = py_decode(getattr(proto, f"decode_{link}"), data, ProtocolError)
        c = c_decode_link(ffi, lib, link, classes, data)
        assert py[0] in DECODE_CODES and c[0] == py[0], (link, data.hex(), py, c)
        assert same_values(py[1], c[1])


def _leaves(v: Any) -> list[Any]:
    if isinstance(v, dict):
        return [x for k in v.values() for x in _leaves(k)]
    if isinstance(v, list):
        return [x for k in v for x in _leaves(k)]
    return [v]


# --------------------------------------------------------------------------------------------
# Encoding: field values anywhere in their C type's range


def _value(f: model.Field) -> st.SearchStrategy[Any]:
    if f.is_struct:
        return st.fixed_dictionaries({m.name: _member(m) for m in f.struct.members})
    t = f.scalar
    if t.is_float:
        return st.floats(width=32 if t.name == "f32" else 64)
    near = [x for x in (f.lo, f.hi, f.lo - 1, f.hi + 1) if t.lo <= x <= t.hi]
    return st.one_of(st.integers(int(t.lo), int(t.hi)), st.sampled_from(near))


def _member(f: model.Field) -> st.SearchStrategy[Any]:
    one = _value(f)
    return st.lists(one, min_size=f.count, max_size=f.count) if f.count else one


MESSAGE_VALUES = st.sampled_from(SPEC_MODEL.messages).flatmap(
    lambda m: st.tuples(st.just(m), st.fixed_dictionaries({f.name: _member(f) for f in m.members})))


@FUZZ
@given(MESSAGE_VALUES)
def test_encoders_agree_on_any_field_values(core: Any, case: tuple[model.Message, dict[str, Any]]) -> None:
    ffi, lib = core
    msg, values = case
    cls = getattr(proto, msg.class_name)
    m = ffi.new(f"struct proto_{msg.name} *")
    c_fill(m, values)
    buf = ffi.new("uint8_t[]", msg.size)
    rc = getattr(lib, f"proto_{msg.name}_encode")(m, buf, msg.size)
    obj = _build(cls, values)
    try:
        data = obj.encode()
    except ProtocolError as exc:
        assert exc.code == ErrorCode.RANGE and rc == lib.UWBLOC_ERR_RANGE, (values, rc)
        return
    assert rc == msg.size, (values, rc)
    assert bytes(ffi.buffer(buf, msg.size)) == data


def _build(cls: type, values: dict[str, Any]) -> Any:
    from .proto_helpers import to_dataclass

    return to_dataclass(cls, values)


# --------------------------------------------------------------------------------------------
# Encoding: any Python object in any field


junk = st.one_of(st.none(), st.booleans(), st.integers(-(1 << 70), 1 << 70), st.floats(), st.text(max_size=3),
                 st.binary(max_size=3), st.lists(st.integers(0, 300), max_size=20).map(tuple),
                 st.just(proto.MacHeader()), st.just(proto.DistanceEntry()), st.just((proto.DistanceEntry(),) * 6))


@FUZZ
@given(st.sampled_from(CLASSES), st.data())
def test_encode_never_raises_anything_but_protocol_error(cls: type, data: Any) -> None:
    obj = cls()
    fields = [f.name for f in dataclasses.fields(cls)]
    if not fields:
        assert obj.encode() == bytes([cls.ID])  # type: ignore[attr-defined]
        return
    for name in data.draw(st.lists(st.sampled_from(fields), min_size=1, max_size=3)):
        obj = dataclasses.replace(obj, **{name: data.draw(junk)})
    try:
        out = obj.encode()
    except ProtocolError as exc:
        assert exc.code in (ErrorCode.ARG, ErrorCode.RANGE)
        return
    assert len(out) == cls.SIZE  # type: ignore[attr-defined]
    assert from_dataclass(cls.decode(out)) is not None  # type: ignore[attr-defined]
