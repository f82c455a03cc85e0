"""The simulated Crazyflie's log subsystem (CRTP port 5): TOC, log blocks and periodic log data.

Behaves like log.c of Bitcraze's crazyflie-firmware (src/modules/src) as cflib sees it:
channel 0 answers TOC requests (V2 commands, 16-bit ids), channel 1 manages blocks and answers
every command with [cmd][block id][errno], channel 2 carries [block id][timestamp ms, 24 bits]
[values] every period. Periods are counted in 10 ms steps by the V1 start command (what cflib
sends) and in ms by the V2 one.
"""
from __future__ import annotations

import errno
import logging
import struct
from dataclasses import dataclass, field

from .crtp_toc import LOG_FORMATS, LOG_TYPES, LogVar, Toc, pack_value

log = logging.getLogger("uwbloc.sim.crtp")

CH_TOC, CH_CONTROL, CH_DATA = 0, 1, 2

CMD_TOC_ITEM_V2, CMD_TOC_INFO_V2 = 2, 3
CMD_DELETE, CMD_START, CMD_STOP, CMD_RESET, CMD_CREATE_V2, CMD_APPEND_V2, CMD_START_V2 = 2, 3, 4, 5, 6, 7, 8

MAX_BLOCKS = 16
MAX_OPS = 128
MAX_PAYLOAD = 26  # 30 bytes minus block id and 3-byte timestamp
MEMORY_VARIABLE = 0xFFFF  # an op naming a raw memory address instead of a TOC id


@dataclass
class _Block:
    ops: list[tuple[int, str]] = field(default_factory=list)  # (variable index, fetch format)
    period_s: float = 0.0
    next_t: float | None = None  # None: stopped

    def size(self) -> int:
        return sum(struct.calcsize(fmt) for _, fmt in self.ops)


class LogToc:
    """The log variables and their TOC, shared by all sessions."""

    def __init__(self, variables: list[LogVar]) -> None:
        self.vars = variables
        self.toc = Toc("log", [(v.name, LOG_TYPES[v.ctype][0]) for v in variables])

    def handle_toc(self, data: bytes) -> bytes | None:
        if not data:
            return None
        if data[0] == CMD_TOC_INFO_V2:
            return struct.pack("<BHIBB", CMD_TOC_INFO_V2, len(self.toc), self.toc.crc, MAX_BLOCKS, MAX_OPS)
        if data[0] == CMD_TOC_ITEM_V2 and len(data) >= 3:
            index = data[1] | data[2] << 8
            if index >= len(self.toc):
                return bytes([CMD_TOC_ITEM_V2])  # the firmware's "no such item"
            return bytes([CMD_TOC_ITEM_V2, data[1], data[2]]) + self.toc.items[index]
        return None  # V1 TOC commands: gone from the firmware; cflib uses them only below protocol 4


class LogBlocks:
    """One client's log blocks (each cflib connection resets them first)."""

    def __init__(self, toc: LogToc) -> None:
        self._toc = toc
        self._blocks: dict[int, _Block] = {}

    def ops_in_use(self) -> int:
        return sum(len(b.ops) for b in self._blocks.values())

    def control(self, data: bytes, now: float) -> tuple[bytes, list[bytes]]:
        """A channel-1 command -> (its answer, log data packets to send right away)."""
        if not data:
            return bytes([0, 0, errno.ENOEXEC]), []
        cmd = data[0]
        block_id = data[1] if len(data) > 1 else 0
        now_packets: list[bytes] = []
        ret = errno.ENOEXEC
        if cmd == CMD_RESET:
            self._blocks.clear()
            ret = 0
        elif cmd == CMD_CREATE_V2:
            ret = self._create(block_id, data[2:])
        elif cmd == CMD_APPEND_V2:
            ret = self._append(block_id, data[2:]) if block_id in self._blocks else errno.ENOENT
        elif cmd == CMD_DELETE:
            ret = 0 if self._blocks.pop(block_id, None) is not None else errno.ENOENT
        elif cmd in (CMD_START, CMD_START_V2):
            if cmd == CMD_START:
                period_ms = 10 * data[2] if len(data) > 2 else 0
            else:
                period_ms = data[2] | data[3] << 8 if len(data) > 3 else 0
            block = self._blocks.get(block_id)
            if block is None:
                ret = errno.ENOENT
            else:
                ret = 0
                if period_ms == 0:  # the firmware's single-shot run
                    now_packets.append(self._sample(block_id, block, now))
                else:
                    block.period_s = period_ms / 1000.0
                    block.next_t = now + block.period_s
        elif cmd == CMD_STOP:
            block = self._blocks.get(block_id)
            if block is None:
                ret = errno.ENOENT
            else:
                block.next_t = None
                ret = 0
        return bytes([cmd, block_id, ret]), now_packets

    def _create(self, block_id: int, ops: bytes) -> int:
        if block_id in self._blocks:
            return errno.EEXIST
        if len(self._blocks) >= MAX_BLOCKS:
            return errno.ENOMEM
        self._blocks[block_id] = _Block()
        ret = self._append(block_id, ops)
        if ret:
            del self._blocks[block_id]  # a block that could not take its variables is not created
        return ret

    def _append(self, block_id: int, ops: bytes) -> int:
        block = self._blocks[block_id]
        new: list[tuple[int, str]] = []
        for i in range(0, len(ops) - len(ops) % 3, 3):
            fetch_type = ops[i] & 0x0F
            var_id = ops[i + 1] | ops[i + 2] << 8
            if var_id == MEMORY_VARIABLE or var_id >= len(self._toc.vars) or fetch_type not in LOG_FORMATS:
                return errno.ENOENT  # raw memory logging has no meaning in the simulator
            new.append((var_id, LOG_FORMATS[fetch_type]))
        size = block.size() + sum(struct.calcsize(fmt) for _, fmt in new)
        if size > MAX_PAYLOAD:
            return errno.E2BIG
        if self.ops_in_use() + len(new) > MAX_OPS:
            return errno.ENOMEM
        block.ops.extend(new)
        return 0

    def _sample(self, block_id: int, block: _Block, now: float) -> bytes:
        ms = int(now * 1000) & 0xFFFFFF
        out = bytearray([block_id, ms & 0xFF, (ms >> 8) & 0xFF, (ms >> 16) & 0xFF])
        for var_id, fmt in block.ops:
            var = self._toc.vars[var_id]
            try:
                value = var.get()
            except Exception as e:  # a broken getter must not stop the server or the block
                log.warning("log variable %s: getter failed: %s", var.name, e)
                value = 0.0
            out += pack_value(fmt, value)
        return bytes(out)

    def next_due(self) -> float | None:
        due = [b.next_t for b in self._blocks.values() if b.next_t is not None]
        return min(due) if due else None

    def due(self, now: float) -> list[bytes]:
        """Log data packets of every block whose time has come."""
        out = []
        for block_id, b in self._blocks.items():
            if b.next_t is None or b.next_t > now:
                continue
            out.append(self._sample(block_id, b, now))
            b.next_t += b.period_s
            if b.next_t <= now:  # fell behind (a stalled server): skip missed samples, keep the phase
                missed = int((now - b.next_t) / b.period_s) + 1
                b.next_t += missed * b.period_s
        return out
