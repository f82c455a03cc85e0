"""The localizer's trace (filtered.csv, the distances figure): raw is what the table held, after
the per-anchor calibration offsets only; corrected is after eq. 5.2, for every method."""
from __future__ import annotations

import numpy as np
import pytest

from uwbloc.estimate.config import LocalizerConfig
from uwbloc.estimate.localizer import Localizer
from uwbloc.estimate.types import VALID

from uwbloc.bench.synthetic import SimConfig, simulate

OFFSETS = {1: 0.05, 4: -0.03}


@pytest.mark.parametrize("method", ["ekf", "solver", "seed"])
def test_raw_is_the_table_and_corrected_is_eq_5_2(method: str) -> None:
    flight = simulate(SimConfig(duration_s=6.0, outlier_rate=0.1, outlier_m=0.6))
    loc = Localizer(LocalizerConfig.from_mapping({"method": method, "correction": {"enabled": True},
                                                  "anchor_offsets_m": OFFSETS}), flight.anchors)
    offsets = np.array([OFFSETS.get(int(a), 0.0) for a in flight.anchors.ids])
    limited = 0
    for batch in flight.batches:
        loc.update(batch)
        trace = loc.trace
        assert trace is not None
        valid = ((batch.flags & VALID) != 0) & (batch.distances_m > 0)
        np.testing.assert_allclose(trace.raw_m[valid], batch.distances_m[valid] - offsets[valid])
        applied = loc.correction.applied  # anchor-set order, which is the batch's order here
        np.testing.assert_allclose(trace.corrected_m[valid & ~applied], trace.raw_m[valid & ~applied])
        assert np.all(trace.corrected_m[valid & applied] != trace.raw_m[valid & applied])
        limited += int(np.sum(valid & applied))
    assert limited > 20  # eq. 5.2 did act on the outliers
    assert int(loc.correction.counts.sum()) == limited
