"""DS-TWR maths of the C core (seed eq. 2.1) against exact rational arithmetic."""
from __future__ import annotations

import random
from fractions import Fraction

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uwbloc._core import ffi, lib

from .exchange import WRAP, Clock, exact_ticks_to_mm, fabricate, mm_of_ticks, mm_per_tick


def c_twr(round1: int, reply1: int, round2: int, reply2: int, delay: int = 0) -> tuple[int, int]:
    iv = ffi.new("struct twr_intervals *", {"round1": round1, "reply1": reply1, "round2": round2, "reply2": reply2})
    out = ffi.new("int32_t *")
    err = lib.twr_distance_mm(iv, delay, out)
    return err, out[0]


def c_distance(round1: int, reply1: int, round2: int, reply2: int, delay: int = 0) -> int:
    err, mm = c_twr(round1, reply1, round2, reply2, delay)
    assert err == 0, err
    return mm


def exact_mm(round1: int, reply1: int, round2: int, reply2: int, delay: int = 0) -> Fraction:
    tof = Fraction(round1 * round2 - reply1 * reply2, round1 + round2 + reply1 + reply2) - delay
    return tof * mm_per_tick()


def test_interval_wraps_at_40_bits() -> None:
    assert lib.twr_interval(5, WRAP - 3) == 8
    assert lib.twr_interval(WRAP - 1, 0) == WRAP - 1
    assert lib.twr_interval(7, 7) == 0
    # bits above 40 (a 64-bit register read) do not leak in
    assert lib.twr_interval((1 << 45) + 10, 4) == 6


@pytest.mark.parametrize("tof_ticks", [1, 213, 1066, 21_319])
def test_exchange_without_drift_is_exact_to_the_tick(tof_ticks: int) -> None:
    ra, rt = 20_000_000, 13_000_017  # unequal replies, in ticks
    round1, reply1 = 2 * tof_ticks + ra, ra
    round2, reply2 = 2 * tof_ticks + rt, rt
    assert Fraction(round1 * round2 - reply1 * reply2, round1 + round2 + reply1 + reply2) == tof_ticks
    assert c_distance(round1, reply1, round2, reply2) == round(tof_ticks * mm_per_tick())


@settings(max_examples=300, deadline=None)
@given(
    round1=st.integers(1, 1 << 30), reply1=st.integers(0, 1 << 30),
    round2=st.integers(1, 1 << 30), reply2=st.integers(0, 1 << 30),
    delay=st.integers(-(1 << 20), 1 << 20),
)
def test_integer_formula_rounds_like_exact_arithmetic(round1: int, reply1: int, round2: int, reply2: int,
                                                      delay: int) -> None:
    exact = exact_mm(round1, reply1, round2, reply2, delay)
    err, got = c_twr(round1, reply1, round2, reply2, delay)
    if abs(exact) > (1 << 31) - 1:  # no int32 holds it: refused, not wrapped
        assert err == lib.UWBLOC_ERR_OVERFLOW
        return
    assert err == 0
    assert abs(got - exact) <= Fraction(1, 2) + Fraction(1, 1000)


def test_limits_are_refused_not_overflowed() -> None:
    iv = ffi.new("struct twr_intervals *", {"round1": (1 << 30) + 1, "reply1": 1, "round2": 5, "reply2": 1})
    out = ffi.new("int32_t *")
    assert lib.twr_distance_mm(iv, 0, out) == lib.UWBLOC_ERR_OVERFLOW
    iv.round1 = 10
    assert lib.twr_distance_mm(iv, 1 << 21, out) == lib.UWBLOC_ERR_ARG
    assert lib.twr_distance_mm(ffi.new("struct twr_intervals *"), 0, out) == lib.UWBLOC_ERR_RANGE
    assert lib.twr_distance_mm(ffi.NULL, 0, out) == lib.UWBLOC_ERR_ARG


@pytest.mark.parametrize("start_s", [0.0, 17.2074 - 0.0003, 17.2074 - 0.0011])
@pytest.mark.parametrize("distance_m", [0.3, 4.2, 11.0])
def test_exchange_straddling_the_40_bit_wrap(start_s: float, distance_m: float) -> None:
    ex = fabricate(distance_m, 300e-6, 410e-6, Clock(offset_ticks=123_456), Clock(offset_ticks=WRAP - 5_000), start_s)
    got = c_distance(*ex.intervals())
    assert abs(got - distance_m * 1000) <= 6  # one tick of truncation per stamp: < 4.7 mm


@pytest.mark.parametrize("ppm_tag, ppm_anchor", [(20, -20), (-20, 20), (20, 20), (-13.5, 7.25)])
def test_drifting_clocks_unequal_replies_under_1mm_formula_error(ppm_tag: float, ppm_anchor: float) -> None:
    distance_m = 7.0
    ex = fabricate(distance_m, 250e-6, 900e-6, Clock(55, ppm_tag), Clock(9_999_999, ppm_anchor))
    r1, p1, r2, p2 = ex.intervals()
    formula = exact_mm(r1, p1, r2, p2)  # the formula without stamp rounding in C
    assert abs(formula - distance_m * 1000) < 1 + 2 * 4.7  # formula error + stamp truncation
    # isolate the formula's own error: stamps at infinite resolution
    tof = Fraction(distance_m) / 299_702_547
    ra, rt = Fraction(250, 10**6), Fraction(900, 10**6)
    ka, kt = 1 + Fraction(ppm_anchor) / 10**6, 1 + Fraction(ppm_tag) / 10**6
    R1, P1 = (2 * tof + ra) * kt, ra * ka
    R2, P2 = (2 * tof + rt) * ka, rt * kt
    ds = (R1 * R2 - P1 * P2) / (R1 + R2 + P1 + P2) * 299_702_547 * 1000
    assert abs(ds - distance_m * 1000) < 1
    # single-sided TWR on the same exchange is off by centimetres: ~ (eB-eA)/2 * Treply (Decawave APS013)
    ss = (R1 - P1) / 2 * 299_702_547 * 1000
    if ppm_tag != ppm_anchor:
        assert abs(ss - distance_m * 1000) > 10
    assert abs(c_distance(r1, p1, r2, p2) - distance_m * 1000) < 10


def test_antenna_delay_is_removed() -> None:
    delay = 16436 * 2
    tof_ticks = 1000
    ra, rt = 20_000_000, 20_000_000
    r1, r2 = 2 * (tof_ticks + delay) + ra, 2 * (tof_ticks + delay) + rt
    assert c_distance(r1, ra, r2, rt, delay) == round(tof_ticks * mm_per_tick())


def test_ticks_to_mm_rounds_symmetrically() -> None:
    assert lib.twr_ticks_to_mm(0) == 0
    assert lib.twr_ticks_to_mm(1000) == round(1000 * mm_per_tick())
    assert lib.twr_ticks_to_mm(-1000) == -lib.twr_ticks_to_mm(1000)


@pytest.mark.parametrize("ticks", [
    6 * 10**10, 61_548_000_000, 1 << 36, 1 << 40, (1 << 41) + 12345, 10**17, 1 << 60,
    1_966_000_000_000_000_000, 1_967_000_000_000_000_000,  # the largest that fit, and beyond
    (1 << 63) - 1, -(1 << 63), -(1 << 62) - 7, -6 * 10**10,
])
def test_ticks_to_mm_is_exact_far_beyond_a_32_bit_product(ticks: int) -> None:
    """The old split overflowed above ~6e10 ticks (q * 299702547 left 64 bits)."""
    assert lib.twr_ticks_to_mm(ticks) == exact_ticks_to_mm(ticks)


def test_ticks_to_mm_exact_on_random_magnitudes() -> None:
    rng = random.Random(8)
    for _ in range(2000):
        t = rng.randrange(-(1 << 63), 1 << 63) >> rng.randrange(0, 63)
        assert lib.twr_ticks_to_mm(t) == exact_ticks_to_mm(t), t


def test_distance_is_exactly_rounded() -> None:
    rng = random.Random(9)
    limit = lib.TWR_MAX_INTERVAL
    iv = ffi.new("struct twr_intervals *")
    mm = ffi.new("int32_t *")
    for _ in range(2000):
        a, b, c, d = (rng.randrange(0, limit + 1) for _ in range(4))
        delay = rng.randrange(-(1 << 20), (1 << 20) + 1)
        iv.round1, iv.reply1, iv.round2, iv.reply2 = a, b, c, d
        if a + b + c + d == 0:
            continue
        want = mm_of_ticks(Fraction(a * c - b * d, a + b + c + d) - delay)
        rc = lib.twr_distance_mm(iv, delay, mm)
        if abs(want) > (1 << 31) - 1:
            assert rc == lib.UWBLOC_ERR_OVERFLOW
        else:
            assert rc == 0 and mm[0] == want, (a, b, c, d, delay)
