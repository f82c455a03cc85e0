"""IEEE 802.15.4 frame check sequence: CRC-16/KERMIT, appended little-endian. The DW1000
appends and checks it in hardware; the simulator and the tests need it in software."""
from __future__ import annotations

import crcmod.predefined

FCS_SIZE = 2

crc16_kermit = crcmod.predefined.mkCrcFun("kermit")


def fcs_append(frame: bytes) -> bytes:
    """frame + its FCS (the bytes a DW1000 puts on the air)."""
    data = bytes(frame)
    return data + int(crc16_kermit(data)).to_bytes(FCS_SIZE, "little")


def fcs_check(frame_with_fcs: bytes) -> bool:
    """True when the last two bytes are the FCS of the bytes before them."""
    data = bytes(frame_with_fcs)
    if len(data) < FCS_SIZE:
        return False
    return int(crc16_kermit(data[:-FCS_SIZE])) == int.from_bytes(data[-FCS_SIZE:], "little")
