"""Fabricated DS-TWR timestamps for tests: two free-running 40-bit clocks with offsets and
drift, and the six timestamps of one exchange (T1 PING tx ... T6 FINAL rx, as in seed eq. 2.1)."""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

TICK_HZ = 63_897_600_000
WRAP = 1 << 40
C_AIR = 299_702_547  # m/s, the core's constant


@dataclass(frozen=True)
class Clock:
    offset_ticks: int = 0
    drift_ppm: float = 0.0

    def stamp(self, t: Fraction) -> int:
        """Counter value at true time t (s), truncated to a tick, wrapped to 40 bits."""
        ticks = Fraction(self.offset_ticks) + t * TICK_HZ * (1 + Fraction(self.drift_ppm) / 1_000_000)
        return int(ticks) % WRAP


@dataclass(frozen=True)
class Exchange:
    t1: int
    t2: int
    t3: int
    t4: int
    t5: int
    t6: int

    def intervals(self) -> tuple[int, int, int, int]:
        """(round1, reply1, round2, reply2), each modulo 2^40."""
        return ((self.t4 - self.t1) % WRAP, (self.t3 - self.t2) % WRAP,
                (self.t6 - self.t3) % WRAP, (self.t5 - self.t4) % WRAP)


def fabricate(distance_m: float, reply_anchor_s: float, reply_tag_s: float,
              tag: Clock = Clock(), anchor: Clock = Clock(), start_s: float = 0.0) -> Exchange:
    tof = Fraction(distance_m) / C_AIR
    t0 = Fraction(start_s)
    return Exchange(
        t1=tag.stamp(t0),
        t2=anchor.stamp(t0 + tof),
        t3=anchor.stamp(t0 + tof + Fraction(reply_anchor_s)),
        t4=tag.stamp(t0 + 2 * tof + Fraction(reply_anchor_s)),
        t5=tag.stamp(t0 + 2 * tof + Fraction(reply_anchor_s) + Fraction(reply_tag_s)),
        t6=anchor.stamp(t0 + 3 * tof + Fraction(reply_anchor_s) + Fraction(reply_tag_s)),
    )


def mm_per_tick() -> Fraction:
    return Fraction(C_AIR * 1000, TICK_HZ)


INT64_MAX = (1 << 63) - 1


def mm_of_ticks(ticks: Fraction | int) -> int:
    """What the core must return for a time of flight of `ticks`: the exact millimetres rounded
    half away from zero (Python's integers and fractions have no overflow to hide)."""
    x = Fraction(ticks) * mm_per_tick()
    mag = (abs(x) * 2 + 1) // 2
    return int(-mag if x < 0 else mag)


def exact_ticks_to_mm(ticks: int) -> int:
    """twr_ticks_to_mm's contract: exact, saturating at +-INT64_MAX where the result cannot fit."""
    return max(-INT64_MAX, min(INT64_MAX, mm_of_ticks(ticks)))
