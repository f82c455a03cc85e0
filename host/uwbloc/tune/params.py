"""The parameters `uwbloc tune` searches, per localizer method, as dotted keys of the `host:`
section (the same keys a config file holds, so the result writes back one to one)."""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any

from uwbloc.estimate.config import LocalizerConfig


@dataclass(frozen=True)
class Param:
    key: str      # dotted path below `host:`, e.g. "distance_filter.w"
    symbol: str   # the seed's name for it, for tables and figure labels
    lo: float     # search bounds, inside what the config accepts
    hi: float

    def clip(self, value: float) -> float:
        # Three significant digits: what is evaluated is exactly what the config file says.
        return float(f"{min(max(value, self.lo), self.hi):.3g}")


#: Seed 5.3: w, v (distance KF, eq. 2.17), w', v' (position KF, eq. 2.18), eq. 5.2's delta-d and rho.
SEED = (
    Param("distance_filter.w", "w", 1e-6, 1.0),
    Param("distance_filter.v", "v", 1e-6, 1.0),
    Param("position_filter.w", "w'", 1e-6, 1.0),
    Param("position_filter.v", "v'", 1e-6, 1.0),
    Param("correction.threshold_m", "delta-d (m)", 0.01, 2.0),
    Param("correction.rho", "rho", 0.01, 1.0),
)

EKF = (
    Param("ekf.accel_noise", "accel noise (m^2/s^3)", 0.01, 400.0),
    Param("range_std_m", "range std (m)", 0.005, 1.0),
    Param("ekf.gate_sigma", "gate (sigma)", 1.0, 20.0),
    Param("ekf.offset_walk", "offset walk (m^2/s)", 1e-8, 1e-1),
)

SOLVER = (
    Param("position_filter.accel_noise", "accel noise (m^2/s^3)", 0.01, 400.0),
    Param("position_filter.v", "v' (m^2)", 1e-6, 1.0),
    Param("solver.loss_scale_m", "huber scale (m)", 0.005, 2.0),
)

BY_METHOD: dict[str, tuple[Param, ...]] = {"seed": SEED, "ekf": EKF, "solver": SOLVER}


def value_of(config: LocalizerConfig, key: str) -> float:
    obj: Any = config
    for part in key.split("."):
        obj = getattr(obj, part)
    return float(obj)


def with_values(mapping: dict[str, Any], values: dict[str, float]) -> dict[str, Any]:
    """A copy of a `host:` mapping with the dotted keys set."""
    out = copy.deepcopy(mapping)
    for key, value in values.items():
        node = out
        *parents, leaf = key.split(".")
        for part in parents:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ValueError(f"{key}: {part} is not a mapping")
        node[leaf] = value
    return out


def ratio_steps(factors: tuple[float, ...], value: float, param: Param) -> list[float]:
    """Candidate values around `value`: multiplicative steps, clipped, without repeats."""
    seen: list[float] = []
    for f in factors:
        v = param.clip(value * f)
        if v not in seen and not math.isclose(v, value, rel_tol=1e-9):
            seen.append(v)
    return seen
