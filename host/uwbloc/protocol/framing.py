"""Serial framing between the base station and the host: COBS([type][fields][crc16 LE]) + 0x00.

crc16 is CRC-16/CCITT-FALSE over type and fields followed by the message's CRC_EXTRA byte, so a
host and a base station built from different specs reject each other's frames. FrameReader
mirrors the C receiver (firmware/common/src/serial_frame.c) decision for decision: the same
frames are delivered and the same drops are counted under the same names."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import crcmod.predefined
from cobs import cobs

from .generated import LINKS, MESSAGES, ErrorCode, ProtocolError, SerialMessage

_SERIAL = LINKS["serial"]
CRC_SIZE = _SERIAL.trailer_size
PAYLOAD_MAX = _SERIAL.max_size + CRC_SIZE
# COBS adds one byte per 254 and one more; the terminator is not counted.
ENCODED_MAX = PAYLOAD_MAX + PAYLOAD_MAX // 254 + 1
FRAME_MAX = ENCODED_MAX + 1

_crc16 = crcmod.predefined.mkCrcFun("crc-ccitt-false")


def frame_crc(msg: bytes, crc_extra: int) -> int:
    return int(_crc16(bytes(msg) + bytes([crc_extra])))


def _message_class(msg: bytes) -> Any:
    if len(msg) < 1:
        raise ProtocolError(ErrorCode.SHORT, "serial message: no type byte")
    cls = MESSAGES["serial"].get(msg[0])
    if cls is None:
        raise ProtocolError(ErrorCode.TYPE, f"serial message: unknown type 0x{msg[0]:02x}")
    return cls


def encode_frame(msg: bytes | bytearray | memoryview | SerialMessage) -> bytes:
    """One frame, terminator included, for an encoded serial message or a serial dataclass.
    Raises ProtocolError (ARG, SHORT, TYPE, LONG, or the message's own encode errors)."""
    if isinstance(msg, (bytes, bytearray, memoryview)):
        data = bytes(msg)
    elif getattr(type(msg), "LINK", None) == "serial":
        data = msg.encode()
    else:
        raise ProtocolError(ErrorCode.ARG,
                            f"encode_frame: expected bytes or a serial message, got {type(msg).__name__}")
    cls = _message_class(data)
    if len(data) != cls.SIZE:
        code = ErrorCode.SHORT if len(data) < cls.SIZE else ErrorCode.LONG
        raise ProtocolError(code, f"{cls.__name__}: {len(data)} bytes, needs {cls.SIZE}")
    crc = frame_crc(data, cls.CRC_EXTRA)
    return bytes(cobs.encode(data + crc.to_bytes(CRC_SIZE, "little"))) + b"\x00"


@dataclass
class FrameStats:
    """What a FrameReader delivered and dropped (same counters as struct serial_frame_stats)."""

    frames: int = 0  # good messages delivered
    garbage: int = 0  # not valid COBS
    crc: int = 0  # CRC mismatch
    truncated: int = 0  # shorter than type + CRC, or than the type's message
    oversized: int = 0  # longer than the largest frame, or than the type's message
    unknown_type: int = 0  # type byte names no serial message
    invalid: int = 0  # good CRC but a field out of range (decode=True only; C leaves it to the decoder)

    @property
    def dropped(self) -> int:
        return self.garbage + self.crc + self.truncated + self.oversized + self.unknown_type + self.invalid


class FrameReader:
    """Incremental receiver: feed() it any chunks of the byte stream; it returns the messages
    whose frames ended in them. Never raises on bad bytes: a bad frame is counted in `stats`
    and dropped, and reading resumes after the next 0x00.

    decode=True returns message dataclasses; decode=False returns the CRC-checked message
    bytes (type and fields), as the C receiver does."""

    def __init__(self, decode: bool = True) -> None:
        self.decode = decode
        self.stats = FrameStats()
        self._pending = bytearray()
        self._dropping = False  # skipping an oversized frame up to its 0x00

    def feed(self, data: bytes) -> list[SerialMessage | bytes]:
        out: list[SerialMessage | bytes] = []
        parts = bytes(data).split(b"\x00")
        for i, part in enumerate(parts):
            ended = i < len(parts) - 1  # a 0x00 followed this part
            if self._dropping:
                if ended:
                    self._dropping = False
                continue
            self._pending += part
            if len(self._pending) > ENCODED_MAX:
                self.stats.oversized += 1
                self._pending.clear()
                self._dropping = not ended
                continue
            if ended:
                frame = bytes(self._pending)
                self._pending.clear()
                if frame:  # an empty frame is an idle line or a flush, not an error
                    self._finish(frame, out)
        return out

    def _finish(self, frame: bytes, out: list[SerialMessage | bytes]) -> None:
        s = self.stats
        try:
            payload = cobs.decode(frame)
        except cobs.DecodeError:
            s.garbage += 1
            return
        if len(payload) < 1 + CRC_SIZE:
            s.truncated += 1
            return
        cls: Any = MESSAGES["serial"].get(payload[0])
        if cls is None:
            s.unknown_type += 1
            return
        msg, crc = payload[:-CRC_SIZE], int.from_bytes(payload[-CRC_SIZE:], "little")
        if frame_crc(msg, cls.CRC_EXTRA) != crc:
            s.crc += 1
            return
        if len(msg) != cls.SIZE:
            if len(msg) < cls.SIZE:
                s.truncated += 1
            else:
                s.oversized += 1
            return
        if self.decode:
            try:
                out.append(cls.decode(msg))
            except ProtocolError:
                s.invalid += 1
                return
        else:
            out.append(bytes(msg))
        s.frames += 1
