"""Generator features the real spec does not use yet (float bounds and NaN, i8/i64/f64, signed
enums, wide flags, constant-only structs, header checks, constant fields, bounded arrays):
generated into a temporary tree from a feature spec, compiled strictly, built into a small
cffi module, and checked for C/Python agreement."""
from __future__ import annotations

import dataclasses
import importlib.util
import json
import random
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from cffi import FFI

from .proto_helpers import (ARM, INCLUDE, STRICT, c_decode, c_fill, from_dataclass, mutations, py_decode,
                            same_values, to_dataclass)
from .test_proto_c_build import use_everything

from uwbloc_gen import emit_c, emit_cdef, emit_golden, emit_py, model  # noqa: E402

FEATURES = """
version: 3
constants:
  BIG: {value: 0x1FFFFFFFF}
  NEG: {value: -5}
errors: {OK: {value: 0}, SHORT: {value: -1}, LONG: {value: -2}, TYPE: {value: -3}, RANGE: {value: -4},
         NOSPACE: {value: -5}, ARG: {value: -8}}
enums:
  f_type: {values: {A: 1, B: 2, C: 3}}
  signed_kind: {values: {NEG: -3, ZERO: 0, POS: 7}}
flags:
  wide: {bits: {LO: {value: 0x0001}, HI: {value: 0x8000}}}
links:
  f:
    max_size: 60
    header: fhdr
    discriminator: {name: type, type: u8, enum: f_type}
structs:
  fhdr:
    fields:
      - {name: magic, type: u16, const: 0xCAFE}
      - {name: hops, type: u8, max: 7}
  marker:
    fields:
      - {name: m, type: u8, const: 0x5A}
  sample:
    fields:
      - {name: angle, type: f32, min: -180.0, max: 180.0}
      - {name: level, type: i8, min: -100}
messages:
  - name: f_a
    link: f
    id: A
    fields:
      - {name: big, type: u64, max: 0xFFFFFFFFFF}
      - {name: small, type: i64}
      - {name: wide_u32, type: u32, min: 10, max: 4000000000}
      - {name: kind, type: i16, enum: signed_kind}
      - {name: bits, type: u16, flags: wide}
      - {name: ratio, type: f64}
      - {name: free, type: f32}
      - {name: pos, type: f32, min: 0.0}
  - name: f_b
    link: f
    id: B
    fields:
      - {name: mark, type: marker}
      - {name: samples, type: sample, count: 3}
      - {name: levels, type: u8, count: 4, min: 1, max: 9}
      - {name: version, type: u8, const: 3}
  - {name: f_c, link: f, id: C, fields: []}
"""


class Features:
    def __init__(self, root: Path) -> None:
        self.spec = model.loads(FEATURES, "features.yaml")
        self.root = root
        for emitter in (emit_c, emit_cdef, emit_py, emit_golden):
            for rel, text in emitter.emit(self.spec).items():
                (root / rel).parent.mkdir(parents=True, exist_ok=True)
                (root / rel).write_text(text, encoding="utf-8")
        self.include = root / "firmware/common/include"
        py = importlib.util.spec_from_file_location("uwbloc_feature_proto", root / "host/uwbloc/protocol/generated.py")
        assert py and py.loader
        self.py = importlib.util.module_from_spec(py)
        sys.modules[py.name] = self.py
        py.loader.exec_module(self.py)
        self.golden = json.loads((root / "protocol/golden_vectors.json").read_text())
        ffi = FFI()
        ffi.cdef((root / "host/uwbloc/core/proto_cdef.h").read_text())
        ffi.set_source("_uwbloc_feature_core", '#include "uwbloc/proto/proto_f.h"',
                       include_dirs=[str(self.include), str(INCLUDE)],
                       extra_compile_args=["-std=c11", "-DUWBLOC_CORE_EXPECTS_PROTO=3"])
        lib_path = ffi.compile(tmpdir=str(root))
        spec = importlib.util.spec_from_file_location("_uwbloc_feature_core", lib_path)
        assert spec and spec.loader
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        self.ffi, self.lib = mod.ffi, mod.lib


@pytest.fixture(scope="module")
def feat(tmp_path_factory: pytest.TempPathFactory) -> Features:
    return Features(tmp_path_factory.mktemp("features"))


@pytest.mark.parametrize("compiler", ["gcc", "arm"])
def test_feature_headers_compile_strictly(feat: Features, compiler: str, tmp_path: Path) -> None:
    cc = ["gcc"] if compiler == "gcc" else ARM
    if shutil.which(cc[0]) is None:
        pytest.skip(f"{cc[0]} not installed")
    src = tmp_path / "use.c"
    src.write_text(use_everything(feat.spec, framing=False))
    # The feature spec is version 3; the real core expects 1, hence the override.
    res = subprocess.run([*cc, *STRICT, "-O2", f"-I{feat.include}", f"-I{INCLUDE}", "-DUWBLOC_CORE_EXPECTS_PROTO=3",
                          "-c", str(src), "-o", str(tmp_path / "use.o")], capture_output=True, text=True)
    assert res.returncode == 0 and not res.stderr, res.stderr


def test_feature_golden_vectors_in_c_and_python(feat: Features) -> None:
    ffi, lib, py = feat.ffi, feat.lib, feat.py
    for m in feat.golden["messages"]:
        cls = getattr(py, m["class"])
        for v in m["vectors"]:
            data = bytes.fromhex(v["hex"])
            assert to_dataclass(cls, v["values"]).encode() == data
            assert same_values(from_dataclass(cls.decode(data)), v["values"])
            cm = ffi.new(f"struct proto_{m['name']} *")
            c_fill(cm, v["values"])
            out = ffi.new("uint8_t[]", len(data))
            assert getattr(lib, f"proto_{m['name']}_encode")(cm, out, len(data)) == len(data)
            assert bytes(ffi.buffer(out, len(data))) == data
    assert lib.PROTO_BIG == py.BIG == 0x1FFFFFFFF and lib.PROTO_NEG == py.NEG == -5
    assert lib.PROTO_WIDE_ALL == 0x8001 and py.SignedKind.NEG == lib.PROTO_SIGNED_KIND_NEG == -3


def _codes(feat: Features, cls: Any, data: bytes) -> tuple[int, int]:
    py = py_decode(cls.decode, data, feat.py.ProtocolError)
    c = c_decode(feat.ffi, feat.lib, cls.NAME, cls, data)
    assert same_values(py[1], c[1])
    return py[0], c[0]


def _with(data: bytes, offset: int, raw: bytes) -> bytes:
    return data[:offset] + raw + data[offset + len(raw):]


def test_float_bounds_refuse_nan_in_both(feat: Features) -> None:
    py, E = feat.py, feat.py.ErrorCode
    good = py.FB().encode()
    assert len(good) == py.FB.SIZE == 25
    sample0 = 5  # hdr 3, type 1, mark 1
    for value, code in ((float("nan"), E.RANGE), (180.5, E.RANGE), (-180.0, 0), (180.0, 0), (float("inf"), E.RANGE)):
        raw = py._PACK_F32.pack(value)
        assert _codes(feat, py.FB, _with(good, sample0, raw)) == (code, code), value
        s = py.Sample(angle=value)
        obj = py.FB(samples=(s, py.Sample(), py.Sample()))
        if code:
            with pytest.raises(py.ProtocolError) as e:
                obj.encode()
            assert e.value.code == code
        else:
            assert obj.encode() == _with(good, sample0, raw)
    a = py.FA(wide_u32=10).encode()
    off = {f.name: f.offset for f in feat.spec.message("f_a").fields}
    for field, value, code in (("free", float("nan"), 0), ("free", float("-inf"), 0), ("pos", float("nan"), E.RANGE),
                               ("pos", float("inf"), 0), ("pos", -1e-30, E.RANGE)):
        raw = py._PACK_F32.pack(value)
        assert _codes(feat, py.FA, _with(a, off[field], raw)) == (code, code), (field, value)


def test_checks_of_headers_constants_enums_flags_arrays(feat: Features) -> None:
    py, E = feat.py, feat.py.ErrorCode
    a = py.FA(wide_u32=10).encode()
    b = py.FB().encode()
    off_a = {f.name: f.offset for f in feat.spec.message("f_a").fields}
    off_b = {f.name: f.offset for f in feat.spec.message("f_b").fields}
    cases = [
        (py.FA, _with(a, 0, b"\xca\xfe"), E.RANGE),  # header constant, byte-swapped
        (py.FA, _with(a, 2, b"\x08"), E.RANGE),  # header member above max
        (py.FA, _with(a, 2, b"\x07"), 0),
        (py.FA, _with(a, off_a["big"], (1 << 40).to_bytes(8, "little")), E.RANGE),
        (py.FA, _with(a, off_a["big"], ((1 << 40) - 1).to_bytes(8, "little")), 0),
        (py.FA, _with(a, off_a["small"], (1 << 63).to_bytes(8, "little")), 0),  # INT64_MIN
        (py.FA, _with(a, off_a["wide_u32"], (9).to_bytes(4, "little")), E.RANGE),
        (py.FA, _with(a, off_a["wide_u32"], (4000000001).to_bytes(4, "little")), E.RANGE),
        (py.FA, _with(a, off_a["wide_u32"], (4000000000).to_bytes(4, "little")), 0),
        (py.FA, _with(a, off_a["kind"], (-3).to_bytes(2, "little", signed=True)), 0),
        (py.FA, _with(a, off_a["kind"], (-2).to_bytes(2, "little", signed=True)), E.RANGE),
        (py.FA, _with(a, off_a["bits"], (0x8001).to_bytes(2, "little")), 0),
        (py.FA, _with(a, off_a["bits"], (0x0002).to_bytes(2, "little")), E.RANGE),
        (py.FB, _with(b, off_b["mark"], b"\x5b"), E.RANGE),  # constant-only struct
        (py.FB, _with(b, off_b["levels"] + 3, b"\x0a"), E.RANGE),
        (py.FB, _with(b, off_b["levels"] + 3, b"\x00"), E.RANGE),
        (py.FB, _with(b, off_b["version"], b"\x04"), E.RANGE),
        (py.FB, _with(b, off_b["samples"] + 4, (-101).to_bytes(1, "little", signed=True)), E.RANGE),
        (py.FC, py.FC().encode(), 0),
    ]
    for cls, data, code in cases:
        assert _codes(feat, cls, data) == (code, code), (cls.__name__, data.hex())
    assert py.FC().encode() == b"\xfe\xca\x00\x03"
    assert py.Marker.SIZE == 1 and not dataclasses.fields(py.Marker)
    assert feat.ffi.sizeof("struct proto_marker") == 1  # the C11 placeholder member
    assert py.FB.decode(b).mark == py.Marker() and py.FB().levels == (1,) * 4  # defaults are valid
    with pytest.raises(py.ProtocolError) as e:
        py.FA(wide_u32=10, kind=-2).encode()
    assert e.value.code == E.RANGE
    with pytest.raises(py.ProtocolError) as e:
        py.FA(wide_u32=10, small=1 << 63).encode()
    assert e.value.code == E.RANGE


def test_feature_mutations_agree(feat: Features) -> None:
    rnd = random.Random(7)
    classes = list(feat.py.MESSAGES["f"].values())
    for m in feat.golden["messages"]:
        for v in m["vectors"]:
            for data in mutations(bytes.fromhex(v["hex"]), rnd):
                for cls in classes:
                    p, c = _codes(feat, cls, data)
                    assert p == c, (cls.__name__, data.hex())
