"""Synthetic ranges for the estimator's tests and benchmarks: the one generator both use.

`random_fixes`: tags drawn uniformly in a room, one noisy range to every anchor (single fixes).
`simulate`: a flight of distance-table polls, as the localizer receives them:

A figure-8 at 1 m height (0.6-1.4 m/s) in a 6 x 6 x 3 m room with 6 anchors at mixed heights.
The tag ranges one anchor every ~2.3 ms in turn; each ranging fails with some probability (the
table then holds the last value and flags it REPLACED) or returns the true distance plus
Gaussian noise, sometimes plus a +0.5 m outlier. Every 15 ms the host polls the table: values in
whole mm, ages in whole ms (saturating at 255), flags as the firmware sets them, and the reply
reaches the host `latency_s` later.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from uwbloc.anchors import AnchorSet
from uwbloc.estimate.localizer import Localizer
from uwbloc.estimate.types import CORRECTED, FRESH, REPLACED, STALE, VALID, RangeBatch

# Corners alternate low / high, one anchor on the ceiling's centre, one low on a wall: with
# anchors on the walls only, z is fixed about twice as poorly as x or y (see test_estimate_crlb).
ROOM_ANCHORS = {
    1: (0.0, 0.0, 0.2),
    2: (6.0, 0.0, 2.8),
    3: (6.0, 6.0, 0.2),
    4: (0.0, 6.0, 2.8),
    5: (3.0, 3.0, 2.95),
    6: (3.0, 0.0, 0.2),
}


def room_anchors() -> AnchorSet:
    return AnchorSet.from_mapping(ROOM_ANCHORS)


def random_fixes(anchors: AnchorSet, n: int, seed: int = 0, sigma: float = 0.05,
                 lo: tuple[float, float, float] = (0.3, 0.3, 0.3),
                 hi: tuple[float, float, float] = (5.7, 5.7, 2.7)) -> tuple[np.ndarray, np.ndarray]:
    """(truth (n, 3), ranges (n, anchors)): tags uniform in the box lo-hi, Gaussian range noise."""
    rng = np.random.default_rng(seed)
    truth = rng.uniform(lo, hi, (n, 3))
    d = np.linalg.norm(truth[:, None, :] - anchors.positions[None], axis=2)
    return truth, d + rng.normal(0.0, sigma, d.shape)


@dataclass
class SimConfig:
    duration_s: float = 20.0
    poll_s: float = 0.015
    ranging_s: float = 0.0023
    ranging_jitter_s: float = 0.0002
    latency_s: float = 0.002
    sigma_m: float = 0.05
    outlier_rate: float = 0.02
    outlier_m: float = 0.5
    failure_rate: float = 0.05
    common_bias_m: float = 0.0
    anchor_bias_m: dict[int, float] = field(default_factory=dict)
    anchor_failure_rate: dict[int, float] = field(default_factory=dict)  # overrides failure_rate
    dead: dict[int, tuple[float, float]] = field(default_factory=dict)  # id -> (from, to) s
    onboard_threshold_m: float = 0.0  # > 0: the firmware applies eq. 5.2
    onboard_rho: float = 0.3
    stale_s: float = 0.5
    omega: float = 0.45  # rad/s of the figure-8 parameter
    height_m: float = 1.0
    seed: int = 1

    @classmethod
    def clean(cls, **kw: Any) -> SimConfig:
        return cls(sigma_m=0.0, outlier_rate=0.0, failure_rate=0.0, **kw)


def truth(t: np.ndarray | float, cfg: SimConfig) -> np.ndarray:
    """Figure-8 centred in the room: x = 3 + 2 sin(wt), y = 3 + 1.2 sin(2wt), z = height."""
    t = np.asarray(t, dtype=float)
    th = cfg.omega * t
    return np.stack([3.0 + 2.0 * np.sin(th), 3.0 + 1.2 * np.sin(2.0 * th), np.full_like(th, cfg.height_m)], axis=-1)


@dataclass
class Flight:
    anchors: AnchorSet
    cfg: SimConfig
    batches: list[RangeBatch]
    true_ranges: np.ndarray  # (polls, N) true distance at each reading's measurement time (NaN none)

    def truth_at(self, t: np.ndarray | float) -> np.ndarray:
        return truth(t, self.cfg)


def simulate(cfg: SimConfig | None = None, anchors: AnchorSet | None = None) -> Flight:
    cfg = cfg or SimConfig()
    anchors = anchors or room_anchors()
    rng = np.random.default_rng(cfg.seed)
    n = len(anchors)
    pos = anchors.positions
    ids = np.array(anchors.ids)
    value = np.zeros(n)
    last_ok = np.full(n, -math.inf)
    last_true = np.full(n, np.nan)
    fresh = np.zeros(n, dtype=bool)
    replaced = np.zeros(n, dtype=bool)
    corrected = np.zeros(n, dtype=bool)
    ever = np.zeros(n, dtype=bool)
    batches: list[RangeBatch] = []
    trues: list[np.ndarray] = []
    t_rng = 0.0
    k = 0
    t_poll = cfg.poll_s
    while t_poll <= cfg.duration_s:
        # every ranging that completes before this poll's snapshot
        while t_rng <= t_poll:
            j = k % n
            a = int(ids[j])
            dead = a in cfg.dead and cfg.dead[a][0] <= t_rng < cfg.dead[a][1]
            if dead or rng.random() < cfg.anchor_failure_rate.get(a, cfg.failure_rate):
                replaced[j] = True
            else:
                true_d = float(np.linalg.norm(truth(t_rng, cfg) - pos[j]))
                noise = rng.normal(0.0, cfg.sigma_m) if cfg.sigma_m > 0 else 0.0
                d = true_d + cfg.common_bias_m + cfg.anchor_bias_m.get(a, 0.0) + noise
                if rng.random() < cfg.outlier_rate:
                    d += cfg.outlier_m
                corrected[j] = False
                if cfg.onboard_threshold_m > 0 and ever[j] and abs(d - value[j]) > cfg.onboard_threshold_m:
                    d = value[j] + cfg.onboard_rho * (d - value[j])
                    corrected[j] = True
                value[j] = round(d * 1000.0) / 1000.0  # distance_mm on the link
                last_ok[j] = t_rng
                last_true[j] = true_d
                fresh[j] = True
                replaced[j] = False
                ever[j] = True
            k += 1
            t_rng += cfg.ranging_s + rng.uniform(-cfg.ranging_jitter_s, cfg.ranging_jitter_s)
        age_ms = np.where(ever, np.minimum(255, np.floor((t_poll - last_ok) * 1000.0 + 1e-9)), 255)
        flags = (
            np.where(ever, VALID, 0)
            | np.where(fresh, FRESH, 0)
            | np.where(replaced & ever, REPLACED, 0)
            | np.where(corrected & ever, CORRECTED, 0)
            | np.where(ever & (t_poll - last_ok > cfg.stale_s), STALE, 0)
        ).astype(np.int64)
        t_host = t_poll + cfg.latency_s
        batches.append(RangeBatch(
            t=t_host,
            anchor_ids=ids.copy(),
            distances_m=np.where(ever, value, 0.0),
            flags=flags,
            measured_t=t_host - age_ms / 1000.0,
            onboard_correction=cfg.onboard_threshold_m > 0,
        ))
        trues.append(np.where(fresh, last_true, np.nan))
        fresh[:] = False
        t_poll += cfg.poll_s
    return Flight(anchors, cfg, batches, np.array(trues))


def run(localizer: Localizer, flight: Flight, skip_s: float = 1.0) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Feed a flight to a localizer; returns (estimates, truth at each estimate's time, statuses)
    for the estimates after `skip_s` (the start-up transient)."""
    est: list[np.ndarray] = []
    tru: list[np.ndarray] = []
    statuses: list[str] = []
    for b in flight.batches:
        e = localizer.update(b)
        if e is None:
            continue
        statuses.append(e.status)
        if b.t < skip_s:
            continue
        est.append(e.position)
        tru.append(flight.truth_at(e.t))
    return np.array(est), np.array(tru), statuses
