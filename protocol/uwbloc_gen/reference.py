"""An encoder independent of both construct and the C headers (nanopb's approach to golden
data): each scalar is packed with Python's `struct` at the offset the model computed, and COBS
and the CRCs are written out from their definitions. Used only to produce golden_vectors.json."""
from __future__ import annotations

import struct
from typing import Any

from .model import Message


def _lookup(values: Any, path: tuple[str | int, ...]) -> Any:
    for key in path:
        values = values[key]
    return values


def pack(msg: Message, values: dict[str, Any]) -> bytes:
    """The bytes of `msg` with field values `values` (nested dicts/lists by member name)."""
    buf = bytearray(msg.size)
    for leaf in msg.leaves():
        v = leaf.field.const if leaf.field.const is not None else _lookup(values, leaf.path)
        struct.pack_into(leaf.type.struct_format, buf, leaf.offset, v)
    return bytes(buf)


def crc16(data: bytes, poly: int, init: int, reflected: bool) -> int:
    """Bitwise CRC-16, no final xor (both CRCs uwbloc uses)."""
    crc = init
    if reflected:
        rpoly = int(f"{poly:016b}"[::-1], 2)
        for byte in data:
            crc ^= byte
            for _ in range(8):
                crc = (crc >> 1) ^ rpoly if crc & 1 else crc >> 1
    else:
        for byte in data:
            crc ^= byte << 8
            for _ in range(8):
                crc = ((crc << 1) ^ poly) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


def crc16_kermit(data: bytes) -> int:
    """802.15.4 FCS: poly 0x1021 reflected, init 0."""
    return crc16(data, 0x1021, 0x0000, True)


def crc16_ccitt_false(data: bytes) -> int:
    """Serial CRC: poly 0x1021, init 0xFFFF, not reflected."""
    return crc16(data, 0x1021, 0xFFFF, False)


def cobs_encode(data: bytes) -> bytes:
    """COBS (Cheshire & Baker): blocks of [code][code-1 non-zero bytes], each but the last
    followed by an implied zero; code 0xFF carries 254 bytes and implies no zero."""
    out = bytearray()
    block = bytearray()
    ended_full = False  # the data ended exactly on a full block: no final block follows
    for byte in data:
        ended_full = False
        if byte == 0:
            out.append(len(block) + 1)
            out += block
            block.clear()
            continue
        block.append(byte)
        if len(block) == 254:
            out.append(0xFF)
            out += block
            block.clear()
            ended_full = True
    if not ended_full:
        out.append(len(block) + 1)
        out += block
    return bytes(out)


def serial_frame(msg: bytes, crc_extra: int) -> bytes:
    crc = crc16_ccitt_false(msg + bytes([crc_extra]))
    return cobs_encode(msg + crc.to_bytes(2, "little")) + b"\x00"


def with_fcs(msg: bytes) -> bytes:
    return msg + crc16_kermit(msg).to_bytes(2, "little")
