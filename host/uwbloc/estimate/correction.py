"""Seed eq. 5.2 threshold correction, applied on the host only where the firmware did not.

A fresh reading that moved more than delta-d from the previous (corrected) value of the same
anchor is pulled back to d_prev + rho (d - d_prev): ranging outliers are mostly single jumps,
while a flying tag moves a range by at most a few cm per poll.
"""
from __future__ import annotations

import numpy as np

from .config import CorrectionConfig
from .types import CORRECTED, FRESH, VALID


class ThresholdCorrection:
    """Per-anchor state of eq. 5.2, vectorised over the N anchors of the configured order."""

    def __init__(self, n: int, config: CorrectionConfig | None = None) -> None:
        self.config = config or CorrectionConfig()
        self.prev = np.full(n, np.nan)  # last corrected value per anchor (NaN: none yet)
        self.applied = np.zeros(n, dtype=bool)  # which readings the host limited last call
        self.counts = np.zeros(n, dtype=np.int64)  # readings limited per anchor since creation

    def reset(self) -> None:
        self.prev[:] = np.nan
        self.applied[:] = False

    def apply(self, d: np.ndarray, flags: np.ndarray, onboard: bool) -> np.ndarray:
        """Corrected copy of `d`. Only fresh, valid readings are judged and become the new
        reference; held values pass unchanged. With `onboard` (the firmware runs eq. 5.2 with a
        non-zero threshold) or a CORRECTED flag the reading is taken as already corrected."""
        out = np.array(d, dtype=float)
        fresh = ((flags & (VALID | FRESH)) == (VALID | FRESH)) & (out > 0)
        host = fresh & ~((flags & CORRECTED) != 0)
        if onboard:
            host[:] = False
        prev = self.prev
        have_prev = ~np.isnan(prev)
        jump = out - prev
        limit = host & have_prev & (np.abs(np.where(have_prev, jump, 0.0)) > self.config.threshold_m)
        out[limit] = prev[limit] + self.config.rho * jump[limit]
        self.applied = limit
        self.counts += limit
        prev[fresh] = out[fresh]
        return out
