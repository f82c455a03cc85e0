"""Error statistics of position estimates against ground truth, and per-anchor ranging stats.

Error vector convention: error = estimate - truth (the estimator's bias has the sign of its
offset; this is the negative of the seed's eq. 5.1, r_vicon - r_uwb).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uwbloc.protocol import DistFlag


@dataclass(frozen=True)
class ErrorStats:
    """RMSE per axis and in 3D, p95 and max of the 3D error, mean error vector."""

    count: int
    rmse_x: float
    rmse_y: float
    rmse_z: float
    rmse_3d: float
    p95_3d: float
    max_3d: float
    mean_error: tuple[float, float, float]  # estimate - truth, metres

    @classmethod
    def from_arrays(cls, estimates: np.ndarray, truth: np.ndarray) -> ErrorStats:
        est = np.asarray(estimates, dtype=float).reshape(-1, 3)
        tru = np.asarray(truth, dtype=float).reshape(-1, 3)
        if est.shape != tru.shape:
            raise ValueError(f"estimates {est.shape} and truth {tru.shape} differ in shape")
        if len(est) == 0:
            raise ValueError("no estimates to score")
        err = est - tru
        if not np.all(np.isfinite(err)):
            raise ValueError("estimates or truth contain NaN or inf")
        axis = np.sqrt(np.mean(err**2, axis=0))
        e3 = np.linalg.norm(err, axis=1)
        return cls(
            count=len(err),
            rmse_x=float(axis[0]),
            rmse_y=float(axis[1]),
            rmse_z=float(axis[2]),
            rmse_3d=float(np.sqrt(np.mean(e3**2))),
            p95_3d=float(np.percentile(e3, 95)),
            max_3d=float(e3.max()),
            mean_error=(float(err[:, 0].mean()), float(err[:, 1].mean()), float(err[:, 2].mean())),
        )

    @property
    def rmse_xy_per_axis(self) -> float:
        """sqrt((rmse_x^2 + rmse_y^2) / 2): comparable with rmse_z."""
        return float(np.sqrt((self.rmse_x**2 + self.rmse_y**2) / 2.0))

    def to_dict(self) -> dict:
        return {
            "rmse_m": {"x": self.rmse_x, "y": self.rmse_y, "z": self.rmse_z, "3d": self.rmse_3d},
            "p95_m": self.p95_3d,
            "max_m": self.max_3d,
            "mean_error_m": list(self.mean_error),
            "count": self.count,
        }


def robust_std(x: np.ndarray, floor: float = 0.0) -> float:
    """1.4826 x the median absolute deviation from the median (the std of a Gaussian, unmoved by
    a minority of outliers), at least `floor`."""
    x = np.asarray(x, dtype=float)
    if not x.size:
        return floor
    return max(1.4826 * float(np.median(np.abs(x - np.median(x)))), floor)


@dataclass(frozen=True)
class AnchorRangingStats:
    """One anchor's readings over a run: failure share and error against true distance."""

    anchor_id: int
    readings: int  # fresh readings (successful rangings seen by the host)
    polls: int
    failure_share: float  # share of polls whose latest ranging had failed (REPLACED)
    bias_m: float  # mean(measured - true) over fresh readings (NaN if none)
    std_m: float  # std of measured - true
    outlier_share: float  # share of |measured - true| > outlier_m


def ranging_stats(anchor_ids: Sequence[int], measured: np.ndarray, true: np.ndarray, flags: np.ndarray, *,
                  fresh_bit: int = int(DistFlag.FRESH), replaced_bit: int = int(DistFlag.REPLACED),
                  outlier_m: float = 0.3) -> list[AnchorRangingStats]:
    """Per-anchor stats from (polls, anchors) arrays of measured and true ranges and flags."""
    measured = np.asarray(measured, dtype=float)
    true = np.asarray(true, dtype=float)
    flags = np.asarray(flags, dtype=np.int64)
    if not (measured.shape == true.shape == flags.shape and measured.ndim == 2):
        raise ValueError("measured, true and flags must be (polls, anchors) arrays of one shape")
    if measured.shape[1] != len(anchor_ids):
        raise ValueError(f"{measured.shape[1]} columns for {len(anchor_ids)} anchors")
    out = []
    for j, a in enumerate(anchor_ids):
        fresh = (flags[:, j] & fresh_bit) != 0
        err = measured[fresh, j] - true[fresh, j]
        out.append(AnchorRangingStats(
            anchor_id=int(a),
            readings=int(fresh.sum()),
            polls=int(len(flags)),
            failure_share=float(np.mean((flags[:, j] & replaced_bit) != 0)) if len(flags) else float("nan"),
            bias_m=float(err.mean()) if err.size else float("nan"),
            std_m=float(err.std()) if err.size else float("nan"),
            outlier_share=float(np.mean(np.abs(err) > outlier_m)) if err.size else float("nan"),
        ))
    return out
