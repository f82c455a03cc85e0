"""The yaw set-up step (pipeline/yaw_setup.py): the heading of a track flown along the body x axis
against the onboard yaw gives the yaw offset."""
from __future__ import annotations

import math

import numpy as np

from uwbloc.pipeline.yaw_setup import YawSetup


def fly(heading_deg: float, onboard_deg: float, length_m: float, noise_m: float = 0.03, seed: int = 1):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    setup = YawSetup((1.0, 3.0))
    h = math.radians(heading_deg)
    for k in range(300):
        t = k * 0.015
        s = max(0.0, min(1.0, (t - 1.0) / 2.0)) * length_m
        p = np.array([1.0 + s * math.cos(h), 2.0 + s * math.sin(h), 1.0]) + rng.normal(0, noise_m, 3)
        out = setup.add(t, p, onboard_deg + rng.normal(0, 0.3))
        if out is not None:
            return out
    return setup.result


def test_the_offset_is_the_heading_against_the_onboard_yaw() -> None:
    r = fly(heading_deg=30.0, onboard_deg=27.0, length_m=1.0)
    assert r is not None and r.offset_deg is not None and abs(r.offset_deg - 3.0) < 2.0
    assert 0.9 < r.track_m < 1.2
    # the sign of the direction comes from the way it went, across the +-180 wrap
    r = fly(heading_deg=-175.0, onboard_deg=170.0, length_m=1.0)
    assert r.offset_deg is not None and abs(((r.offset_deg - 15.0) + 180) % 360 - 180) < 2.0


def test_a_track_too_short_measures_nothing() -> None:
    r = fly(heading_deg=0.0, onboard_deg=0.0, length_m=0.1)
    assert r is not None and r.offset_deg is None and "under 0.3 m" in r.note
