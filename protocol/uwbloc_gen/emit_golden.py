"""protocol/golden_vectors.json: field values and expected bytes for every message, plus serial
frames (COBS + CRC) and UWB frames with their FCS, all from the independent reference encoder.

Values come from a RNG seeded by the message name, so adding a message leaves the others'
vectors unchanged. Per message: the low end of every range, the high end, and two random
vectors (enums pick members, flags pick subsets of the defined bits, floats are f32-exact)."""
from __future__ import annotations

import json
import random
import struct
from typing import Any

from . import BANNER
from .model import Field, Message, Spec
from .reference import crc16_ccitt_false, crc16_kermit, pack, serial_frame, with_fcs

KINDS = ("low", "high", "random", "random")
FLOAT_SPAN = 1.0e4  # random floats stay readable; low/high vectors take the extremes


def _round(f: Field, x: float) -> float:
    if f.scalar.name == "f32":
        return float(struct.unpack("<f", struct.pack("<f", x))[0])
    return x


def _value(f: Field, kind: str, rng: random.Random) -> Any:
    if f.is_struct:
        return {m.name: _member(m, kind, rng) for m in f.struct.members}
    if f.enum is not None:
        members = [v.value for v in f.enum.values]
        return min(members) if kind == "low" else max(members) if kind == "high" else rng.choice(members)
    if f.flags is not None:
        mask = f.flags.mask
        return 0 if kind == "low" else mask if kind == "high" else rng.getrandbits(mask.bit_length()) & mask
    if f.scalar.is_float:
        if kind in ("low", "high"):
            return _round(f, float(f.lo if kind == "low" else f.hi))
        lo, hi = max(float(f.lo), -FLOAT_SPAN), min(float(f.hi), FLOAT_SPAN)
        return min(max(_round(f, rng.uniform(lo, hi)), float(f.lo)), float(f.hi))
    return int(f.lo) if kind == "low" else int(f.hi) if kind == "high" else rng.randint(int(f.lo), int(f.hi))


def _member(f: Field, kind: str, rng: random.Random) -> Any:
    if f.count:
        return [_value(f, kind, rng) for _ in range(f.count)]
    return _value(f, kind, rng)


def vectors(m: Message) -> list[dict[str, Any]]:
    rng = random.Random(f"uwbloc-golden/{m.name}")  # str seeds are stable across runs and versions
    out = []
    for kind in KINDS:
        values = {f.name: _member(f, kind, rng) for f in m.members}
        out.append({"kind": kind, "values": values, "hex": pack(m, values).hex()})
    return out


def emit(spec: Spec) -> dict[str, str]:
    messages = []
    serial_frames = []
    uwb_frames = []
    for m in spec.messages:
        vs = vectors(m)
        messages.append({"name": m.name, "class": m.class_name, "link": m.link.name, "id": m.id,
                         "size": m.size, "fingerprint": f"0x{m.fingerprint:08x}", "crc_extra": m.crc_extra,
                         "vectors": vs})
        trailer = m.link.trailer
        if trailer is None:
            continue
        for i, v in enumerate(vs):
            msg = bytes.fromhex(v["hex"])
            if trailer.crc == "crc-ccitt-false":
                crc = crc16_ccitt_false(msg + bytes([m.crc_extra]))
                serial_frames.append({"message": m.name, "vector": i, "msg": msg.hex(), "crc": f"0x{crc:04x}",
                                      "frame": serial_frame(msg, m.crc_extra).hex()})
            elif trailer.crc == "kermit":
                uwb_frames.append({"message": m.name, "vector": i, "frame": with_fcs(msg).hex()})
    doc = {
        "_comment": BANNER,
        "proto_version": spec.version,
        "spec_hash": f"0x{spec.spec_hash:08x}",
        "crc_check": {"input": b"123456789".hex(), "kermit": f"0x{crc16_kermit(b'123456789'):04x}",
                      "crc-ccitt-false": f"0x{crc16_ccitt_false(b'123456789'):04x}"},
        "messages": messages,
        "serial_frames": serial_frames,
        "uwb_frames": uwb_frames,
    }
    return {"protocol/golden_vectors.json": json.dumps(doc, indent=1, ensure_ascii=False) + "\n"}
