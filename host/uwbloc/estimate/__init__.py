"""Host-side localization maths: eq. 5.2 correction, distance and position filters, the
Gauss-Newton solver, z from one anchor, a range EKF, anchor status analysis and the CRLB.

`Localizer(LocalizerConfig.from_mapping(d), anchors).update(batch)` is the entry point; every
stage is also usable on its own.
"""
from ..configfile import ConfigError
from .config import LocalizerConfig, describe
from .crlb import CrlbResult, crlb_covariance, crlb_rmse, gdop
from .localizer import Localizer
from .solver import GaussNewtonSolver, SolverResult, solve_position
from .status import AnchorMonitor, StatusEvent
from .types import (CORRECTED, FRESH, REPLACED, STALE, VALID, BatchError, PositionEstimate, RangeBatch,
                    RangeTrace)
from .zfix import ZFix, z_from_anchor

__all__ = [
    "AnchorMonitor", "BatchError", "ConfigError", "CORRECTED", "CrlbResult", "FRESH", "GaussNewtonSolver",
    "Localizer", "LocalizerConfig", "PositionEstimate", "RangeBatch", "RangeTrace", "REPLACED", "SolverResult",
    "STALE", "StatusEvent", "VALID", "ZFix", "crlb_covariance", "crlb_rmse", "describe", "gdop", "solve_position",
    "z_from_anchor",
]
