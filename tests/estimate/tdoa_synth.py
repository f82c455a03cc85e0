"""Synthetic TDoA flights for the host's TDoA model: the anchors broadcast in turn, the tag
pairs each packet with the previous one it heard, and every 15 ms the host gets each pair's
mean, count and mean time, as the tag's table reports them.

Noise follows the broadcast chain: each packet's arrival at the tag has a Gaussian error (and
an NLOS delay while that anchor's path to the tag is blocked), and the newer anchor's receive
time of the older packet has its own error, so one TDoA has std sqrt(3) times one receive
error and pairs with an anchor in common are correlated, as in the firmware.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from uwbloc.anchors import AnchorSet
from uwbloc.bench.synthetic import SimConfig, truth
from uwbloc.estimate.tdoa import TdoaBatch

ROOM8 = {1: (0.0, 0.0, 0.2), 2: (6.0, 0.0, 2.8), 3: (6.0, 6.0, 0.2), 4: (0.0, 6.0, 2.8),
         5: (0.0, 0.0, 2.8), 6: (6.0, 0.0, 0.2), 7: (6.0, 6.0, 2.8), 8: (0.0, 6.0, 0.2)}


def room8() -> AnchorSet:
    return AnchorSet.from_mapping(ROOM8)


@dataclass(frozen=True)
class TdoaSimConfig:
    duration_s: float = 20.0
    slot_s: float = 0.0005
    poll_s: float = 0.015
    tdoa_std_m: float = 0.15        # one TDoA; each receive error is tdoa_std / sqrt(3)
    loss: float = 0.05              # each packet lost at the tag with this probability
    nlos_prob: float = 0.0          # per anchor and NLOS window: its path to the tag is blocked
    nlos_bias_m: float = 0.5
    nlos_window_s: float = 0.3
    omega: float = 0.45
    height_m: float = 1.0
    seed: int = 1
    dead: dict[int, float] = field(default_factory=dict)  # anchor -> from (s)


@dataclass
class TdoaFlight:
    anchors: AnchorSet
    cfg: TdoaSimConfig
    batches: list[TdoaBatch]

    def truth_at(self, t: float | np.ndarray) -> np.ndarray:
        return truth(t, SimConfig(omega=self.cfg.omega, height_m=self.cfg.height_m))


@dataclass
class Measurements:
    """Every TDoA the tag computes: at t, d(b) - d(a) with b the newer packet's anchor."""
    t: np.ndarray
    a: np.ndarray
    b: np.ndarray
    tdoa_m: np.ndarray


def measure(cfg: TdoaSimConfig, anchors: AnchorSet) -> Measurements:
    rng = np.random.default_rng(cfg.seed)
    ids = sorted(anchors.ids)
    pos = {a: anchors.position(a) for a in ids}
    sc = SimConfig(omega=cfg.omega, height_m=cfg.height_m)
    n_packets = int(cfg.duration_s / cfg.slot_s)
    t = np.arange(n_packets) * cfg.slot_s
    who = np.array([ids[k % len(ids)] for k in range(n_packets)])
    p = truth(t, sc)
    d = np.array([np.linalg.norm(p[k] - pos[who[k]]) for k in range(n_packets)])
    rx_sigma = cfg.tdoa_std_m / math.sqrt(3)
    windows = int(cfg.duration_s / cfg.nlos_window_s) + 1
    blocked = {a: rng.random(windows) < cfg.nlos_prob for a in ids}
    nlos = np.array([cfg.nlos_bias_m if blocked[who[k]][int(t[k] / cfg.nlos_window_s)] else 0.0
                     for k in range(n_packets)])
    arrival = d + nlos + rng.normal(0.0, rx_sigma, n_packets)  # what the tag's stamps say, in metres
    heard = rng.random(n_packets) >= cfg.loss
    for a, since in cfg.dead.items():
        heard &= ~((who == a) & (t >= since))
    out: list[tuple[float, int, int, float]] = []
    last = -1  # the latest packet the tag heard
    for k in np.flatnonzero(heard).tolist():
        if last >= 0 and k - last < len(ids) and who[last] != who[k]:
            z = arrival[k] - arrival[last] - rng.normal(0.0, rx_sigma)  # newer anchor's receive error
            out.append((t[k], int(who[last]), int(who[k]), z))
        last = k
    cols = np.array(out, dtype=float).reshape(-1, 4).T
    return Measurements(cols[0], cols[1].astype(int), cols[2].astype(int), cols[3])


def fly(cfg: TdoaSimConfig = TdoaSimConfig(), anchors: AnchorSet | None = None) -> TdoaFlight:
    anchors = anchors or room8()
    rng = np.random.default_rng(cfg.seed + 1)
    m = measure(cfg, anchors)
    batches: list[TdoaBatch] = []
    sums: dict[tuple[int, int], list[float]] = {}
    next_poll = cfg.poll_s
    for t, a, b, z in zip(m.t.tolist(), m.a.tolist(), m.b.tolist(), m.tdoa_m.tolist()):
        while t >= next_poll:
            batches.append(_batch(next_poll, sums, rng))
            sums = {}
            next_poll += cfg.poll_s
        key, val = ((a, b), z) if a < b else ((b, a), -z)
        s = sums.setdefault(key, [0.0, 0.0, 0])
        s[0] += val
        s[1] += t
        s[2] += 1
    return TdoaFlight(anchors, cfg, batches)


def _batch(t_poll: float, sums: dict[tuple[int, int], list[float]], rng: np.random.Generator) -> TdoaBatch:
    keys = sorted(sums)
    count = np.array([sums[k][2] for k in keys], dtype=int)
    mean = np.array([sums[k][0] for k in keys]) / np.maximum(count, 1)
    mean_t = np.array([sums[k][1] for k in keys]) / np.maximum(count, 1)
    # the wire: mm values, ages in whole ms (the host adds half a millisecond back)
    mm = np.round(mean * 1000) / 1000
    age_ms = np.floor((t_poll - mean_t) * 1000)
    return TdoaBatch(t=t_poll, anchor_a=np.array([k[0] for k in keys], dtype=int),
                     anchor_b=np.array([k[1] for k in keys], dtype=int), tdoa_m=mm, count=count,
                     measured_t=t_poll - (age_ms + 0.5) / 1000)
