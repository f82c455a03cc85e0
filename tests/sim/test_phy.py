"""DW1000 frame air time against the figures of the DW1000 User Manual (frame duration)."""
from __future__ import annotations

import pytest

from uwbloc.sim.phy import PhyMode


@pytest.mark.parametrize("length, us", [(16, 182.5), (30, 196.9), (51, 224.6)])
def test_air_time_at_6m8_prf64_preamble128(length: int, us: float) -> None:
    assert PhyMode().air_time_s(length) * 1e6 == pytest.approx(us, abs=0.1)


def test_slower_modes_take_longer_and_rmarker_follows_the_preamble() -> None:
    fast, slow = PhyMode(), PhyMode(data_rate_kbps=110, preamble_symbols=1024)
    assert slow.air_time_s(20) > 5 * fast.air_time_s(20)
    assert fast.rmarker_s == pytest.approx((128 + 8) * 1017.63e-9)


def test_bad_modes_are_refused() -> None:
    with pytest.raises(ValueError, match="data_rate_kbps"):
        PhyMode(data_rate_kbps=1000)
    with pytest.raises(ValueError, match="preamble"):
        PhyMode(preamble_symbols=100)
