"""argparse types for bounded numbers: a bad value is a usage error naming its range."""
from __future__ import annotations

import argparse
import math
from collections.abc import Callable


def seconds(maximum: float) -> Callable[[str], float]:
    """A duration in seconds: a finite number in (0, maximum]."""
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
        if not math.isfinite(v) or not 0 < v <= maximum:
            raise argparse.ArgumentTypeError(f"{text} s is outside (0, {maximum:g}] s")
        return v
    parse.__name__ = "seconds"
    return parse


def count(lo: int, hi: int, unit: str = "") -> Callable[[str], int]:
    """A whole number in [lo, hi]."""
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{v}{unit} is outside {lo}-{hi}{unit}")
        return v
    parse.__name__ = "count"
    return parse
