"""Messages in and out of the localizer: one poll of the distance table, one pose estimate."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from uwbloc.protocol import AGE_SATURATION_MS, DistFlag

# Bits of a distance-table entry's flags (protocol/uwbloc.yaml, dist_flag), as plain ints.
VALID = int(DistFlag.VALID)  # the entry holds a distance
FRESH = int(DistFlag.FRESH)  # a ranging succeeded that no reply the host received carried yet
REPLACED = int(DistFlag.REPLACED)  # the latest ranging failed; the value is the last valid one
CORRECTED = int(DistFlag.CORRECTED)  # the firmware limited this value by eq. 5.2
STALE = int(DistFlag.STALE)  # no successful ranging within the table's stale time

AGE_SATURATION_S = AGE_SATURATION_MS * 1e-3  # an age this long means "this long or more"


class BatchError(ValueError):
    """A RangeBatch is malformed or names an anchor the localizer does not know."""


@dataclass
class RangeBatch:
    """One poll of the onboard distance table."""

    t: float  # host time (s) when the reply arrived
    anchor_ids: np.ndarray  # (N,) int, configured order
    distances_m: np.ndarray  # (N,) float; 0 = no value yet
    flags: np.ndarray  # (N,) int, bits above
    measured_t: np.ndarray  # (N,) float: t - age of each reading (ages in whole ms, saturating at 255 ms)
    onboard_correction: bool  # whether the firmware applies eq. 5.2


@dataclass
class PositionEstimate:
    """The localizer's answer for one batch. Only status "ok" is meant to steer a vehicle.

    status: "ok"; "init" (first estimate of a new track); "coasting" (no usable reading, the
    motion model's prediction); "uncertain" (the filter's position std exceeds its limit);
    "degenerate" (anchor geometry cannot fix the position); "insufficient" (too few usable
    anchors); "maxiter" (the solver did not converge; position is its last iterate).
    """

    t: float
    position: np.ndarray  # (3,) metres
    velocity: np.ndarray | None  # (3,) m/s when the method has a motion model
    covariance: np.ndarray | None  # (3, 3) m^2
    used: np.ndarray  # (N,) bool in batch order: reading went into this estimate
    residuals_m: np.ndarray  # (N,) measured - predicted range; NaN where no reading this batch
    status: str
    offset_m: float | None = None  # common range offset when it is estimated


@dataclass
class RangeTrace:
    """Per-anchor intermediate values of the last batch, in batch order (for fig. 5.13 plots).

    raw_m: the table's values (after per-anchor calibration offsets); corrected_m: after eq.
    5.2 (host or onboard); filtered_m: the distance filter's output (seed) or the range the
    estimate predicts (solver, ekf). NaN where there is no value.
    """

    t: float
    anchor_ids: np.ndarray
    raw_m: np.ndarray
    corrected_m: np.ndarray
    filtered_m: np.ndarray
    fresh: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
