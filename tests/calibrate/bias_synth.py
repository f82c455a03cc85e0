"""Synthetic sessions with truth for the range-bias calibration: a tag flying a slow 3-D
Lissajous path through a 6 x 6 x 3 m room (elevations from about -60 to +60 degrees), ranging
the anchors in turn every 2.5 ms, and motion capture at 100 Hz.

Each anchor's readings are the true distance plus
- a constant (antenna delays: 0.15-0.40 m short, as uncalibrated DW1000s read),
- a smooth low-order angle pattern in sin(el), sin^2(el), cos(el)cos(az), cos(el)sin(az)
  (amplitudes up to about 15 cm, as antenna-orientation measurements report),
- heavy-tailed noise (Student t with 3 degrees of freedom, scaled to `noise_m`),
- NLOS episodes: a two-state Markov chain per anchor; while blocked, a positive extra path
  of 0.2-1 m per episode plus extra jitter,
and some failed rangings (0 m)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from uwbloc.anchors import AnchorSet
from uwbloc.range_bias import features
from uwbloc.recording import RangeLog
from uwbloc.truth import TruthTrack

ANCHORS = {
    1: (0.0, 0.0, 0.2), 2: (0.0, 6.0, 2.8), 3: (6.0, 0.0, 2.8), 4: (6.0, 6.0, 0.2),
    5: (3.0, 3.0, 2.95), 6: (3.0, 0.0, 0.2), 7: (0.0, 3.0, 1.5), 8: (6.0, 3.0, 0.3),
}


@dataclass
class SynthConfig:
    duration_s: float = 60.0
    ranging_s: float = 0.0025
    truth_hz: float = 100.0
    noise_m: float = 0.04
    nlos_enter_hz: float = 0.08      # per anchor: how often a blocked episode starts
    nlos_mean_s: float = 1.5         # mean episode length
    failure_rate: float = 0.05
    pattern_m: float = 0.15          # largest angle-pattern coefficient
    constant_m: tuple[float, float] = (-0.40, -0.15)
    speed: float = 1.0               # scales the path's angular rates
    z_range: tuple[float, float] = (0.4, 2.4)
    seed: int = 1
    terms: dict[int, np.ndarray] = field(default_factory=dict)  # filled: true coefficients per anchor


def anchors() -> AnchorSet:
    return AnchorSet.from_mapping(ANCHORS)


def path(t: np.ndarray, cfg: SynthConfig) -> np.ndarray:
    w = cfg.speed
    zlo, zhi = cfg.z_range
    return np.column_stack([3.0 + 2.3 * np.sin(0.31 * w * t), 3.0 + 2.3 * np.sin(0.47 * w * t + 1.0),
                            (zlo + zhi) / 2 + (zhi - zlo) / 2 * np.sin(0.23 * w * t + 0.5)])


def true_terms(cfg: SynthConfig) -> dict[int, np.ndarray]:
    rng = np.random.default_rng(cfg.seed + 1000)
    out = {}
    for a in ANCHORS:
        c = rng.uniform(*cfg.constant_m)
        pattern = rng.uniform(-cfg.pattern_m, cfg.pattern_m, 4)
        out[a] = np.array([c, *pattern, 0.0])
    return out


@dataclass(frozen=True)
class Synth:
    anchors: AnchorSet
    log: RangeLog
    truth_t: np.ndarray
    truth_xyz: np.ndarray
    terms: dict[int, np.ndarray]     # the true coefficients (TERMS order)
    nlos: np.ndarray                 # per log row: the reading was blocked

    @property
    def truth(self) -> TruthTrack:
        return TruthTrack(self.truth_t, self.truth_xyz)


def session(cfg: SynthConfig | None = None) -> Synth:
    cfg = cfg or SynthConfig()
    rng = np.random.default_rng(cfg.seed)
    anc = anchors()
    terms = cfg.terms or true_terms(cfg)
    n = int(cfg.duration_s / cfg.ranging_s)
    t = np.arange(n) * cfg.ranging_s + rng.uniform(0, 2e-4, n)
    ids = np.array(anc.ids)[np.arange(n) % len(anc)]
    rows = np.arange(n) % len(anc)
    tag = path(t, cfg)
    x = features(tag - anc.positions[rows])  # its last column is the true distance
    coef = np.array([terms[int(a)] for a in ids])
    measured = x[:, -1] + np.einsum("ij,ij->i", x, coef) + cfg.noise_m / np.sqrt(3.0) * rng.standard_t(3, n)
    nlos = np.zeros(n, dtype=bool)
    for k in range(len(anc)):  # a two-state Markov chain per anchor, stepped at its own readings
        mine = np.flatnonzero(rows == k)
        step = len(anc) * cfg.ranging_s
        p_in, p_out = cfg.nlos_enter_hz * step, step / cfg.nlos_mean_s
        blocked, extra = False, 0.0
        for i in mine:
            if blocked and rng.random() < p_out:
                blocked = False
            elif not blocked and rng.random() < p_in:
                blocked, extra = True, rng.uniform(0.2, 1.0)
            if blocked:
                nlos[i] = True
                measured[i] += extra + rng.normal(0, 0.1)
    failed = rng.random(n) < cfg.failure_rate
    mm = np.where(failed, 0, np.round(np.clip(measured, 0.001, 65.0) * 1000)).astype(np.int64)
    tt = np.arange(0.0, cfg.duration_s + 1.0 / cfg.truth_hz, 1.0 / cfg.truth_hz)
    return Synth(anc, RangeLog(t, ids, mm), tt, path(tt, cfg), terms, nlos & ~failed)
