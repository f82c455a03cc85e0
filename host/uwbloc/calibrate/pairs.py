"""Anchor-to-anchor distances: one robust mean per unordered pair (seed 4.3.2: "averages and
filters the data").

Both directions of a pair measure the same distance (DS-TWR is symmetric in the two devices'
antenna delays), so their readings are pooled. Readings further than `reject_k` robust standard
deviations (1.4826 x MAD, at least `floor_m`) from the median are outliers — a blocked path
(NLOS) reads long by tens of centimetres — and are dropped before averaging."""
from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from uwbloc.metrics import robust_std

Pair = tuple[int, int]  # (lower id, higher id)


@dataclass(frozen=True)
class Reading:
    initiator: int
    responder: int
    index: int
    distance_m: float

    @property
    def pair(self) -> Pair:
        a, b = self.initiator, self.responder
        return (a, b) if a < b else (b, a)


@dataclass(frozen=True)
class PairStats:
    pair: Pair
    received: int         # good readings, both directions
    used: int             # after outlier rejection
    mean_m: float         # the pair's distance
    std_m: float          # spread of the used readings
    sem_m: float          # standard error of mean_m
    median_m: float
    forward_m: float | None   # mean of the readings the lower id initiated (None: none)
    backward_m: float | None  # and the higher id

    @property
    def rejected(self) -> int:
        return self.received - self.used


@dataclass(frozen=True)
class PairFilter:
    reject_k: float = 4.0    # outlier threshold in robust standard deviations
    floor_m: float = 0.01    # the robust std is at least this (a pair of identical readings)
    min_used: int = 3        # pairs with fewer good readings are not used


def pair_stats(readings: Iterable[Reading], flt: PairFilter = PairFilter()) -> dict[Pair, PairStats]:
    """Statistics of every pair with at least `flt.min_used` readings after rejection."""
    by_pair: dict[Pair, list[Reading]] = defaultdict(list)
    for r in readings:
        if r.initiator != r.responder and r.distance_m > 0 and math.isfinite(r.distance_m):
            by_pair[r.pair].append(r)
    out: dict[Pair, PairStats] = {}
    for pair in sorted(by_pair):
        rs = by_pair[pair]
        d = np.array([r.distance_m for r in rs])
        med = float(np.median(d))
        sigma = robust_std(d, flt.floor_m)
        keep = np.abs(d - med) <= flt.reject_k * sigma
        used = d[keep]
        if used.size < flt.min_used:
            continue
        std = float(used.std(ddof=1)) if used.size > 1 else 0.0
        fwd = [r.distance_m for r, k in zip(rs, keep) if k and r.initiator == pair[0]]
        bwd = [r.distance_m for r, k in zip(rs, keep) if k and r.initiator == pair[1]]
        out[pair] = PairStats(pair, int(d.size), int(used.size), float(used.mean()), std,
                              std / math.sqrt(used.size), med,
                              float(np.mean(fwd)) if fwd else None, float(np.mean(bwd)) if bwd else None)
    return out


def weight_sigma(s: PairStats, floor_m: float = 0.003) -> float:
    """The standard deviation a pair's mean enters the least squares with: its standard error,
    but not below `floor_m`, so a lucky pair of near-identical readings cannot pin the solution
    (effects the model lacks — antenna orientation, multipath — are millimetres at least)."""
    return math.hypot(s.sem_m, floor_m)
