"""The 802.15.4 short-address plan of the spec (firmware/common/include/uwbloc/address.h in C):
anchors, tags and the base station in disjoint blocks, so no anchor id 0-255 can name a tag, the
base station or broadcast."""
from __future__ import annotations

from .generated import ADDR_ANCHOR_BASE, ADDR_TAG_BASE

ID_MAX = 0xFF  # anchor ids and tag slots are one byte


def anchor_address(anchor_id: int) -> int:
    """Short address of anchor `anchor_id` (0-255, as the Crazyflie numbers its anchors)."""
    if not 0 <= anchor_id <= ID_MAX:
        raise ValueError(f"anchor id {anchor_id} is outside 0-{ID_MAX}")
    return ADDR_ANCHOR_BASE + anchor_id


def tag_address(slot: int) -> int:
    """Short address of tag `slot` (0-255: the last byte of its Crazyradio address)."""
    if not 0 <= slot <= ID_MAX:
        raise ValueError(f"tag slot {slot} is outside 0-{ID_MAX}")
    return ADDR_TAG_BASE + slot


def anchor_id_of(address: int) -> int | None:
    """The anchor id an address belongs to, None if it is not an anchor's."""
    return address - ADDR_ANCHOR_BASE if ADDR_ANCHOR_BASE <= address <= ADDR_ANCHOR_BASE + ID_MAX else None
