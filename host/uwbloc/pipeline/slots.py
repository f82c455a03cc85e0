"""The TWR time slot the host gives its Crazyflie (docs/multi-tag.md): the room's slot count and
this Crazyflie's slot, checked as the deck will check them (`host.slots`, `host.slot`, and
`uwbloc run --slots M --slot N`)."""
from __future__ import annotations

from uwbloc.configfile import ConfigError
from uwbloc.protocol import MAX_SLOTS


def check_slots(slots: int | None, slot: int | None, where: str) -> tuple[int | None, int | None]:
    """(slot count, slot) or ConfigError naming `where` + the key. None keeps the deck's count;
    a slot of None is the radio address's (its last byte modulo the count)."""
    if slots is not None and not 0 <= slots <= MAX_SLOTS:
        raise ConfigError(f"{where}slots: {slots} is not a slot count (0-{MAX_SLOTS}; 0 = no slots)")
    if slot is not None:
        if slots is None:
            raise ConfigError(f"{where}slot: a slot needs a slot count (slots)")
        if (slots == 0 and slot != 0) or (slots > 0 and not 0 <= slot < slots):
            raise ConfigError(f"{where}slot: {slot} is not one of the {slots} slots (0-{max(0, slots - 1)})")
    return slots, slot
