"""The DW1000 driver's delayed transmission (the radio ops' tx_start_at, which the TDoA anchor
sends every packet with) against the register model: on the 512-tick grid, refused when too
close or past, aborted when the chip raises HPDWARN (User Manual 3.3). The same cases catch
drivers with a wrong register, bit or step (test_dw1000_mutations.py)."""
from __future__ import annotations

import pytest

from .delayed_tx_checks import CASES


@pytest.mark.parametrize("name", sorted(CASES))
def test_delayed_tx(core, name: str) -> None:  # type: ignore[no-untyped-def]
    ffi, lib = core
    assert CASES[name](ffi, lib) == []


def test_the_ops_table_has_delayed_tx(radios, core) -> None:  # type: ignore[no-untyped-def]
    """The TDoA anchor refuses a radio without it (tdoa_anchor_init): the DW1000's has it."""
    ffi, lib = core
    bus = radios()
    assert bus.init() == 0
    anchor = ffi.new("struct tdoa_anchor *")
    cfg = ffi.new("struct tdoa_anchor_config *", {"pan_id": 0xDECA, "address": 0x0101, "anchor_id": 1,
                                                  "slot": 1, "slot_count": 4, "slot_us": 1000})
    assert lib.tdoa_anchor_init(anchor, cfg, bus.radio()) == 0
