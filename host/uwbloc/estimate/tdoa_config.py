"""Settings of the TDoA localizer: the `host.tdoa` section (docs/tdoa.md)."""
from __future__ import annotations

from dataclasses import dataclass

from ..configfile import between, ge, gt, opt


@dataclass(frozen=True)
class TdoaConfig:
    """TDoA localizer: EKF on the tag's TDoA table (mode tdoa, replay --tdoa)."""

    tdoa_std_m: float = opt(0.15, "std of one TDoA measurement; a poll's mean of n has std / sqrt(n)", gt(0))
    arrival_share: float = opt(
        0.33, "share of a TDoA's variance from the tag's receive error of each packet (correlates pairs with an "
              "anchor in common; 0: independent pairs)", between(0, 0.5))
    accel_noise: float = opt(4.0, "white-acceleration spectral density of the motion model, m^2/s^3", gt(0))
    nlos_sigma: float = opt(
        3.0, "drop every pair of an anchor whose packets arrive late by more than this many standard deviations "
             "(NLOS: a blocked anchor delays all its pairs alike); 0: off", ge(0))
    gate_sigma: float = opt(5.0, "drop a TDoA whose innovation exceeds this many standard deviations (NLOS)", gt(0))
    huber_k: float = opt(2.0, "beyond this many standard deviations a TDoA is down-weighted (Huber); 0: off", ge(0))
    start_std_m: float = opt(0.1, "prior position std at a given take-off point (replay --start)", gt(0))
    init_velocity_std: float = opt(0.5, "prior velocity std when a track starts, m/s", gt(0))
    max_age_s: float = opt(0.1, "TDoA older than this when the reply arrives are not used", gt(0))
    max_position_std_m: float = opt(
        0.5, "position std beyond which the status is 'uncertain' and the track restarts", gt(0))
    reinit_after_s: float = opt(
        0.5, "restart the track from a fresh fix after this long with every TDoA rejected", gt(0))
    diverged_after_polls: int = opt(8, "restart after this many polls in a row rejecting most TDoA", ge(1))
