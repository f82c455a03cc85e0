"""The simulated Crazyflie's parameter subsystem (CRTP port 2): TOC, read, write, misc.

As param_logic.c of Bitcraze's crazyflie-firmware (src/modules/src) answers cflib: channel 0
TOC (V2 and V1 commands), channel 1 read ([id][status][value] in V2), channel 2 write (echoes
[id][value]), channel 3 misc (set by name, extended type, default value, persistence). A client
uses 16-bit ids once it has asked for the V2 TOC info, as the firmware decides.
"""
from __future__ import annotations

import errno
import logging
import struct

from .crtp_toc import PARAM_READ_ONLY, PARAM_TYPES, ParamVar, Toc, pack_value, split_name, unpack_value

log = logging.getLogger("uwbloc.sim.crtp")

CH_TOC, CH_READ, CH_WRITE, CH_MISC = 0, 1, 2, 3
CMD_TOC_ITEM, CMD_TOC_INFO, CMD_TOC_ITEM_V2, CMD_TOC_INFO_V2 = 0, 1, 2, 3
MISC_SET_BY_NAME, MISC_EXTENDED_TYPE, MISC_PERSIST_STORE, MISC_PERSIST_STATE = 0, 2, 3, 4
MISC_PERSIST_CLEAR, MISC_DEFAULT, MISC_EXTENDED_TYPE_V2, MISC_DEFAULT_V2 = 5, 6, 7, 8
PERSIST_NOT_STORED = 0


class ParamSession:
    """What the firmware remembers per client: whether it speaks the V2 (16-bit id) protocol."""

    def __init__(self) -> None:
        self.v2 = False


class Params:
    def __init__(self, params: list[ParamVar]) -> None:
        self.vars = params
        self.formats = [PARAM_TYPES[p.ctype][1] for p in params]
        self.toc = Toc("param", [(p.name, PARAM_TYPES[p.ctype][0] | (0 if p.set else PARAM_READ_ONLY))
                                 for p in params])
        self._by_name = {split_name(p.name): i for i, p in enumerate(params)}
        # Defaults are the values at start-up, as the firmware's are its initialised data.
        self._defaults = [self._value(i) for i in range(len(params))]

    def _value(self, index: int) -> bytes:
        p = self.vars[index]
        try:
            return pack_value(self.formats[index], p.get())
        except Exception as e:
            log.warning("parameter %s: getter failed: %s", p.name, e)
            return pack_value(self.formats[index], 0)

    def _write(self, index: int, raw: bytes) -> bool:
        p = self.vars[index]
        if p.set is None:
            return False  # read-only: cflib refuses before sending; the firmware ignores it
        try:
            p.set(unpack_value(self.formats[index], raw))
        except ValueError as e:
            log.info("parameter %s: value refused: %s", p.name, e)
            return False
        except Exception as e:
            log.warning("parameter %s: setter failed: %s", p.name, e)
            return False
        return True

    def handle(self, session: ParamSession, channel: int, data: bytes) -> bytes | None:
        """One request -> the answer on the same channel, or None for none."""
        try:
            if channel == CH_TOC:
                return self._toc(session, data)
            if channel == CH_READ:
                return self._read(session, data)
            if channel == CH_WRITE:
                return self._write_cmd(session, data)
            if channel == CH_MISC:
                return self._misc(data)
        except (IndexError, struct.error):
            log.debug("short param request on channel %d: %s", channel, data.hex())
        return None

    def _toc(self, session: ParamSession, data: bytes) -> bytes | None:
        cmd = data[0]
        n = len(self.toc)
        if cmd == CMD_TOC_INFO_V2:
            session.v2 = True
            return struct.pack("<BHI", cmd, n, self.toc.crc)
        if cmd == CMD_TOC_ITEM_V2:
            index = data[1] | data[2] << 8
            return bytes([cmd]) if index >= n else bytes(data[:3]) + self.toc.items[index]
        if cmd == CMD_TOC_INFO:
            return struct.pack("<BBI", cmd, min(n, 255), self.toc.crc)
        if cmd == CMD_TOC_ITEM:
            index = data[1]
            return bytes([cmd]) if index >= n else bytes([cmd, index]) + self.toc.items[index]
        return None

    def _id(self, session: ParamSession, data: bytes) -> tuple[int, bytes, bytes]:
        """(index, id bytes as sent, rest of the packet)."""
        if session.v2:
            return data[0] | data[1] << 8, bytes(data[:2]), bytes(data[2:])
        return data[0], bytes(data[:1]), bytes(data[1:])

    def _read(self, session: ParamSession, data: bytes) -> bytes:
        index, ident, _ = self._id(session, data)
        if index >= len(self.vars):
            return ident + bytes([errno.ENOENT]) if session.v2 else bytes([0xFF, index, errno.ENOENT])
        return ident + (b"\0" if session.v2 else b"") + self._value(index)

    def _write_cmd(self, session: ParamSession, data: bytes) -> bytes:
        index, ident, raw = self._id(session, data)
        if index >= len(self.vars):
            return ident + bytes([errno.ENOENT]) if session.v2 else bytes([0xFF, index, errno.ENOENT])
        if len(raw) == struct.calcsize(self.formats[index]):
            self._write(index, raw)
        # Echo the value now in force, so a refused write shows as the unchanged value and
        # cflib's parameter updater (which waits for this echo) never stalls.
        return ident + self._value(index)

    def _misc(self, data: bytes) -> bytes | None:
        cmd = data[0]
        if cmd == MISC_SET_BY_NAME:
            parts = bytes(data[1:]).split(b"\0", 2)
            if len(parts) < 3 or not parts[2]:
                return None
            group, name, rest = parts[0].decode("latin-1"), parts[1].decode("latin-1"), parts[2]
            head = bytes(data[: 1 + len(parts[0]) + 1 + len(parts[1]) + 1])
            index = self._by_name.get((group, name))
            if index is None:
                return head + bytes([errno.ENOENT])
            if rest[0] != PARAM_TYPES[self.vars[index].ctype][0]:
                return head + bytes([errno.EINVAL])
            if self.vars[index].set is None:
                return head + bytes([errno.EACCES])
            ok = self._write(index, rest[1:1 + struct.calcsize(self.formats[index])])
            return head + bytes([0 if ok else errno.EINVAL])
        ident = bytes(data[1:3])
        index = data[1] | data[2] << 8
        known = index < len(self.vars)
        if cmd == MISC_EXTENDED_TYPE or cmd == MISC_EXTENDED_TYPE_V2:
            return bytes([cmd]) + ident + bytes([errno.ENOENT])  # no parameter has an extended type
        if cmd == MISC_DEFAULT:
            return bytes([cmd]) + ident + (self._defaults[index] if known else bytes([errno.ENOENT]))
        if cmd == MISC_DEFAULT_V2:
            return bytes([cmd]) + ident + (b"\0" + self._defaults[index] if known else bytes([errno.ENOENT]))
        if cmd in (MISC_PERSIST_STORE, MISC_PERSIST_CLEAR):
            return bytes([cmd]) + ident + bytes([errno.ENOENT])  # nothing is persistent in the simulator
        if cmd == MISC_PERSIST_STATE:
            return bytes([cmd]) + ident + (bytes([PERSIST_NOT_STORED]) + self._value(index) if known
                                           else bytes([errno.ENOENT]))
        return None
