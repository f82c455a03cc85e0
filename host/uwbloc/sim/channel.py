"""What a UWB link adds to the straight-line time of flight: the range errors of real DW1000
radios (docs/simulation.md gives every parameter with its public source).

Per node (every anchor and the Crazyflie's deck), drawn once from the scenario's seed and the
node's address, so a device is the same in `uwbloc calibrate --sim` and `uwbloc sim`:
- an antenna-delay error: the node's share of the range bias, uniform in a range per role;
- an antenna pattern: a range bias that depends on the direction of the other node in this
  node's own frame (z up; x along the anchor's mounting yaw, or the Crazyflie's body x), at
  elevation el and azimuth az:
      f = a1 (sin^2 el - 1/3) + a2 cos^2 el cos 2az + a3 cos^2 el sin 2az
          + c . u,   u = (cos el cos az, cos el sin az, sin el)
  The even terms (a1..a3: the group delay growing towards the antenna's axis, the board's
  two-fold ripple in azimuth) are scaled so their peak |f| over all directions is
  `amplitude_m` times U(0.5, 1); c is a phase-centre offset (the linear part of a pattern:
  a displaced antenna), of length `phase_centre_m` times U(0, 1) in a random direction. The
  -1/3 makes the pattern average zero over the sphere: the constant is the antenna delay.
Per link:
- the received level's bias (APS011's range bias against RX level, free-space path loss);
- NLOS: a two-state Markov process (line of sight / blocked). Episodes last log-uniform in
  `episode_s`; a blocked link's first path arrives `extra_m` (uniform, drawn per episode) late
  and with `jitter_m` more jitter. Links from the Crazyflie to nodes below its rotor plane are
  blocked more often (the body shadows them): their share ramps up by `body_share` as the
  elevation seen from the deck goes from `body_elevation_deg[0]` down to `[1]`.
- first-path jitter that grows with distance, with heavier tails than a Gaussian (Student t).
"""
from __future__ import annotations

import math
import random
from collections import deque
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np


@dataclass(frozen=True)
class AntennaDelayModel:
    """Each node's antenna-delay error, as its share of every range it takes part in (m)."""
    anchor_bias_m: tuple[float, float] = (0.0, 0.0)  # uniform in [lo, hi] per anchor
    tag_bias_m: tuple[float, float] = (0.0, 0.0)     # the Crazyflie's deck


@dataclass(frozen=True)
class OrientationModel:
    amplitude_m: float = 0.0          # peak |bias| of one node's even pattern terms (times U(0.5, 1))
    phase_centre_m: float = 0.0       # length of its phase-centre offset (times U(0, 1))


@dataclass(frozen=True)
class NlosModel:
    share: float = 0.0                # long-run share of time a Crazyflie link is blocked
    anchor_share: float = 0.0         # the same for anchor-to-anchor links (self-localization)
    episode_s: tuple[float, float] = (0.5, 5.0)
    extra_m: tuple[float, float] = (0.1, 1.0)
    jitter_m: float = 0.0             # extra std of one ranging while blocked
    body_share: float = 0.0           # added share for links below the Crazyflie's rotor plane
    body_elevation_deg: tuple[float, float] = (5.0, -10.0)  # ramp: 0 at the first, full at the second

    @property
    def mean_episode_s(self) -> float:
        lo, hi = self.episode_s
        return lo if hi <= lo else (hi - lo) / math.log(hi / lo)


@dataclass(frozen=True)
class PowerBiasModel:
    """APS011's range bias against the received signal level (64 MHz PRF, 500 MHz channel):
    leading-edge detection reads short at strong signals and long at weak ones."""
    enabled: bool = False
    rsl_at_1m_dbm: float = -58.8     # received level at 1 m (free space, channel 2, -41.3 dBm/MHz)


# APS011 (Decawave, "Sources of error in DW1000 based two-way ranging schemes"), range bias in
# cm for PRF 64 MHz on a 500 MHz channel, from -93 dBm received level in 2 dB steps.
_APS011_RSL0_DBM = -93.0
_APS011_BIAS_CM = (8.1, 7.6, 7.1, 6.2, 4.9, 4.2, 3.5, 2.1, 0.0, -2.7, -5.1, -6.9, -8.2, -9.3, -10.0, -10.5, -11.0)


def power_bias_m(distance_m: float, rsl_at_1m_dbm: float) -> float:
    """Range bias at this distance (free-space loss: 20 log10 d), linear between table rows."""
    rsl = rsl_at_1m_dbm - 20.0 * math.log10(max(distance_m, 0.1))
    x = (rsl - _APS011_RSL0_DBM) / 2.0
    last = len(_APS011_BIAS_CM) - 1
    if x <= 0:
        return _APS011_BIAS_CM[0] / 100
    if x >= last:
        return _APS011_BIAS_CM[last] / 100
    i = int(x)
    f = x - i
    return ((1 - f) * _APS011_BIAS_CM[i] + f * _APS011_BIAS_CM[i + 1]) / 100


class ChannelModel(Protocol):
    """The parameters a channel needs (the scenario's `radio:`, medium.RadioModel)."""

    @property
    def antenna_delays(self) -> AntennaDelayModel: ...

    @property
    def orientation(self) -> OrientationModel: ...

    @property
    def nlos(self) -> NlosModel: ...

    @property
    def power_bias(self) -> PowerBiasModel: ...


def has_errors(m: ChannelModel) -> bool:
    """Whether the model adds anything to a link (else the medium skips the channel)."""
    d, o, n = m.antenna_delays, m.orientation, m.nlos
    return (any(d.anchor_bias_m) or any(d.tag_bias_m) or o.amplitude_m > 0 or o.phase_centre_m > 0
            or n.share > 0 or n.anchor_share > 0 or n.body_share > 0 or m.power_bias.enabled)


def _peak(coef: np.ndarray) -> float:
    """max |f| of the even terms over the sphere, on a fine grid."""
    z = np.linspace(-1.0, 1.0, 81)
    az = np.linspace(0.0, 2 * np.pi, 120, endpoint=False)
    zz, aa = np.meshgrid(z, az)
    r2 = 1 - zz ** 2
    f = coef[0] * (zz ** 2 - 1 / 3) + coef[1] * r2 * np.cos(2 * aa) + coef[2] * r2 * np.sin(2 * aa)
    return float(np.abs(f).max())


@dataclass(frozen=True)
class NodeErrors:
    """One node's own contribution to every link it is on."""
    bias_m: float                               # antenna-delay share of the range
    pattern: tuple[float, float, float]         # a1..a3 of f
    phase_centre: tuple[float, float, float]    # c of f, metres, in the node's frame
    mount_yaw_deg: float    # anchors: their frame's x axis (facing the room); the deck turns with its yaw

    @classmethod
    def draw(cls, model: ChannelModel, seed: int, address: int, is_tag: bool, facing_deg: float = 0.0) -> NodeErrors:
        """facing_deg: the direction an anchor is mounted towards (the room's centre); its
        frame's x axis is that, give or take 20 degrees."""
        # Own generator per node: the same device whatever else is in the arena.
        rng = random.Random(f"uwbloc-node:{seed}:{address}")
        lo, hi = model.antenna_delays.tag_bias_m if is_tag else model.antenna_delays.anchor_bias_m
        bias = rng.uniform(lo, hi) if hi != lo else lo
        o = model.orientation
        pattern = (0.0, 0.0, 0.0)
        if o.amplitude_m > 0:
            coef = np.array([rng.gauss(0, 1) for _ in range(3)])
            coef *= o.amplitude_m * rng.uniform(0.5, 1.0) / _peak(coef)
            pattern = (float(coef[0]), float(coef[1]), float(coef[2]))
        centre = (0.0, 0.0, 0.0)
        if o.phase_centre_m > 0:
            v = np.array([rng.gauss(0, 1) for _ in range(3)])
            v *= o.phase_centre_m * rng.uniform(0.0, 1.0) / np.linalg.norm(v)
            centre = (float(v[0]), float(v[1]), float(v[2]))
        return cls(bias, pattern, centre, 0.0 if is_tag else facing_deg + rng.uniform(-20.0, 20.0))

    def pattern_m(self, ux: float, uy: float, uz: float, yaw_deg: float) -> float:
        """f for the world unit vector u towards the other node, this node turned by yaw_deg."""
        a1, a2, a3 = self.pattern
        cx, cy, cz = self.phase_centre
        if not (a1 or a2 or a3 or cx or cy or cz):
            return 0.0
        y = math.radians(yaw_deg + self.mount_yaw_deg)
        c, s = math.cos(y), math.sin(y)
        bx, by = c * ux + s * uy, -s * ux + c * uy  # u in the node's frame
        cos2, sin2 = bx * bx - by * by, 2 * bx * by  # cos^2 el cos 2az, cos^2 el sin 2az
        return a1 * (uz * uz - 1.0 / 3.0) + a2 * cos2 + a3 * sin2 + cx * bx + cy * by + cz * uz


#: NLOS episodes each link remembers (its statistics, for tests and figures).
EPISODES_KEPT = 1000


class _LinkState:
    __slots__ = ("blocked", "episodes", "extra", "t", "t_end")

    def __init__(self) -> None:
        self.blocked = False
        self.t = 0.0
        self.t_end = 0.0
        self.extra = 0.0
        # (from, to, extra): the sim's truth, the latest EPISODES_KEPT (a flight may last hours)
        self.episodes: deque[tuple[float, float, float]] = deque(maxlen=EPISODES_KEPT)


class Channel:
    """Link errors for a medium: `excess_m` (the extra path a frame sees) and
    `jitter_scale` (NLOS jitter), per pair of nodes, as time goes on."""

    def __init__(self, model: ChannelModel, rng: random.Random) -> None:
        self.model = model
        self.rng = rng
        self._links: dict[tuple[int, int], _LinkState] = {}
        self.nodes: dict[int, NodeErrors] = {}
        self.tag_addresses: set[int] = set()
        self._cache: dict[tuple[int, int], tuple[float, float, bool]] = {}
        self.hold_s = 0.001  # an exchange's frames span < 1 ms; the tag moves < 5 mm meanwhile
        self._power = model.power_bias.enabled

    def add_node(self, address: int, errors: NodeErrors, is_tag: bool) -> None:
        self.nodes[address] = errors
        if is_tag:
            self.tag_addresses.add(address)

    def link(self, key: tuple[int, int]) -> _LinkState:
        st = self._links.get(key)
        if st is None:
            st = self._links[key] = _LinkState()
        return st

    def _nlos(self, st: _LinkState, t: float, share: float) -> None:
        """Advance one link's Markov chain to time t."""
        n = self.model.nlos
        if st.blocked:
            if t < st.t_end:
                st.t = t
                return
            st.blocked = False
            st.episodes[-1] = (st.episodes[-1][0], st.t_end, st.extra)
            since = st.t_end
        else:
            since = st.t
        st.t = t
        if share <= 0.0 or t <= since:
            return
        rate = share / (1.0 - share) / n.mean_episode_s  # LOS -> NLOS, per second
        if self.rng.random() < 1.0 - math.exp(-rate * (t - since)):
            lo, hi = n.episode_s
            st.blocked = True
            st.t_end = t + (math.exp(self.rng.uniform(math.log(lo), math.log(hi))) if hi > lo else lo)
            st.extra = self.rng.uniform(*n.extra_m)
            st.episodes.append((t, st.t_end, st.extra))

    def excess(self, src: Any, pa: tuple[float, float, float], dst: Any, pb: tuple[float, float, float],
               t: float) -> tuple[float, bool]:
        """(extra path in metres, blocked) of the link src -> dst now. The nodes are RadioNodes
        (address, and yaw: a function of time for a node that turns, else None). The errors
        are the same both ways and change slowly, so one evaluation serves the frames of an
        exchange (`hold_s`)."""
        a, b = src.address, dst.address
        key = (a, b) if a < b else (b, a)
        cached = self._cache.get(key)
        if cached is not None and t - cached[0] < self.hold_s:
            return cached[1], cached[2]
        dx, dy, dz = pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]
        d = math.sqrt(dx * dx + dy * dy + dz * dz) or 1e-9
        ux, uy, uz = dx / d, dy / d, dz / d
        nodes = self.nodes
        extra = 0.0
        na = nodes.get(a)
        if na is not None:
            extra += na.bias_m + na.pattern_m(ux, uy, uz, src.yaw(t) if src.yaw else 0.0)
        nb = nodes.get(b)
        if nb is not None:
            extra += nb.bias_m + nb.pattern_m(-ux, -uy, -uz, dst.yaw(t) if dst.yaw else 0.0)
        m = self.model
        if self._power:
            extra += power_bias_m(d, m.power_bias.rsl_at_1m_dbm)
        n = m.nlos
        tag_a = a in self.tag_addresses
        if tag_a or b in self.tag_addresses:
            share = n.share
            if n.body_share > 0:
                # elevation of the other node seen from the deck (its frame turns only in yaw)
                el = math.degrees(math.asin(uz if tag_a else -uz))
                top, full = n.body_elevation_deg
                w = min(max((top - el) / (top - full), 0.0), 1.0) if top != full else float(el <= full)
                share += n.body_share * w
        else:
            share = n.anchor_share
        if share > 0.95:
            share = 0.95
        st = self._links.get(key)
        if st is None:
            st = self._links[key] = _LinkState()
        if share > 0 or st.blocked:
            self._nlos(st, t, share)
        if st.blocked:
            extra += st.extra
        self._cache[key] = (t, extra, st.blocked)
        return extra, st.blocked

    def blocked(self, a: int, b: int) -> bool:
        """The a-b link is in an NLOS episode (as of its last frame)."""
        st = self._links.get((a, b) if a < b else (b, a))
        return st is not None and st.blocked

    def episodes(self, a: int, b: int) -> list[tuple[float, float, float]]:
        """Blocked intervals of the a-b link so far (the last one may still be open)."""
        st = self._links.get((a, b) if a < b else (b, a))
        return list(st.episodes) if st is not None else []
