"""The core's DS-TWR arithmetic on the real instruction set: twr.c built for the Cortex-M4F and
run under QEMU (mps2-an386, semihosting), every result compared with exact rational arithmetic
(Python's integers cannot overflow: a bug shared by the host and ARM builds still fails here)
over random and edge-case vectors, and with the host build."""
from __future__ import annotations

import random
import shutil
import subprocess
from fractions import Fraction
from pathlib import Path

import pytest

from ..core.exchange import exact_ticks_to_mm, mm_of_ticks

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent / "qemu"
COMMON = ROOT / "firmware" / "common"
TICK_HZ, C_AIR = 63_897_600_000, 299_702_547
MASK = (1 << 40) - 1

pytestmark = pytest.mark.skipif(
    shutil.which("arm-none-eabi-gcc") is None or shutil.which("qemu-system-arm") is None,
    reason="needs arm-none-eabi-gcc (with libnewlib-arm-none-eabi) and qemu-system-arm")


def _vectors(core_lib) -> tuple[list, list, list]:  # type: ignore[no-untyped-def]
    rng = random.Random(20240501)
    limit = core_lib.TWR_MAX_INTERVAL
    dist = []
    for _ in range(300):  # realistic exchanges: 0..60 m, replies of 0.1..5 ms, +-20 ppm clocks
        tof = rng.randrange(0, 60 * TICK_HZ // C_AIR)
        r1, r2 = rng.randrange(6_000_000, 320_000_000), rng.randrange(6_000_000, 320_000_000)
        # the other clock's reply, seen by this clock, is off by its drift
        ea, eb = rng.uniform(-20e-6, 20e-6), rng.uniform(-20e-6, 20e-6)
        round1 = round(2 * tof + r1 * (1 + ea) / (1 + eb)) + rng.randrange(-3, 4)
        round2 = round(2 * tof + r2 * (1 + eb) / (1 + ea)) + rng.randrange(-3, 4)
        dist.append((round1, r1, round2, r2, rng.choice([0, 0, 32872, -500])))
    for _ in range(100):  # anything within the limits, including negative results
        dist.append(tuple(rng.randrange(0, limit + 1) for _ in range(4)) + (rng.randrange(-(1 << 20), 1 << 20),))
    dist += [  # edges: zero denominator, limits, overflow, refused antenna delays
        (0, 0, 0, 0, 0), (limit, 0, limit, 0, 0), (limit, limit, limit, limit, 0),
        (limit + 1, 0, 0, 0, 0), (100, 200, 100, 200, 0), (1000, 10, 1000, 10, 1 << 20),
        (1000, 10, 1000, 10, (1 << 20) + 1), (1000, 10, 1000, 10, -(1 << 20) - 1),
    ]
    intervals = [(rng.randrange(0, 1 << 40), rng.randrange(0, 1 << 40)) for _ in range(50)]
    intervals += [(5, MASK - 5), (0, MASK), (MASK, 0), (0, 0), ((1 << 41) + 3, 1)]
    ticks = [rng.randrange(-(1 << 40), 1 << 40) for _ in range(50)] + [0, 1, -1, 213, -213,
                                                                         (1 << 62), -(1 << 62)]
    ticks += [rng.randrange(-(1 << 63), 1 << 63) >> rng.randrange(0, 63) for _ in range(100)]
    ticks += [6 * 10**10, 61_548_000_000, 1_966_000_000_000_000_000, (1 << 63) - 1, -(1 << 63)]
    return dist, intervals, ticks


def _header(dist, intervals, ticks) -> str:  # type: ignore[no-untyped-def]
    lines = ["#include <stdint.h>",
             "struct distance_vector { uint64_t round1, reply1, round2, reply2; int32_t antenna_delay; };",
             "struct interval_vector { uint64_t later, earlier; };",
             "static const struct distance_vector distance_vectors[] = {"]
    lines += [f"\t{{{a}u, {b}u, {c}u, {d}u, {e}}}," for a, b, c, d, e in dist]
    lines += ["};", "static const struct interval_vector interval_vectors[] = {"]
    lines += [f"\t{{{a}u, {b}u}}," for a, b in intervals]
    lines += ["};", "static const int64_t tick_vectors[] = {"]
    lines += [f"\t(INT64_C({t + 1}) - 1)," if t == -(1 << 63) else f"\tINT64_C({t})," for t in ticks]
    lines += ["};", ""]
    return "\n".join(lines)


def test_twr_on_cortex_m4_matches_host(core, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    ffi, lib = core
    dist, intervals, ticks = _vectors(lib)
    (tmp_path / "vectors.h").write_text(_header(dist, intervals, ticks))
    elf = tmp_path / "twr_runner.elf"
    subprocess.run([
        "arm-none-eabi-gcc", "-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16",
        "-std=c11", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wconversion", "-Wshadow", "-O2",
        "--specs=rdimon.specs", "-T", str(HERE / "mps2_an386.ld"),
        "-I", str(tmp_path), "-I", str(COMMON / "include"),
        str(HERE / "startup.c"), str(HERE / "twr_runner.c"), str(COMMON / "src" / "twr.c"),
        "-o", str(elf)], check=True)
    run = subprocess.run(["qemu-system-arm", "-M", "mps2-an386", "-nographic", "-monitor", "none",
                          "-semihosting-config", "enable=on,target=native", "-kernel", str(elf)],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stdout + run.stderr
    lines = run.stdout.split("\n")
    assert "done" in lines

    def value(kind: str, text: str) -> int:
        if kind == "D":
            return int(text)
        v = int(text, 16)  # 64-bit two's complement
        return v - (1 << 64) if kind == "T" and v >= 1 << 63 else v

    out = {(p[0], int(p[1])): [value(p[0], x) for x in p[2:]]
           for p in (ln.split() for ln in lines) if p and p[0] in "DIT"}
    assert len(out) == len(dist) + len(intervals) + len(ticks)
    mm = ffi.new("int32_t *")
    iv = ffi.new("struct twr_intervals *")
    ok = 0
    for i, (a, b, c, d, delay) in enumerate(dist):
        iv.round1, iv.reply1, iv.round2, iv.reply2 = a, b, c, d
        mm[0] = 0
        rc = lib.twr_distance_mm(iv, delay, mm)
        assert out[("D", i)] == [rc, mm[0] if rc == 0 else 0], (i, a, b, c, d, delay)
        if rc == 0:  # and exactly what exact arithmetic rounds to
            assert mm[0] == mm_of_ticks(Fraction(a * c - b * d, a + b + c + d) - delay), (i, mm[0])
            ok += 1
    assert ok >= 300
    for i, (later, earlier) in enumerate(intervals):
        assert out[("I", i)] == [lib.twr_interval(later & ((1 << 64) - 1), earlier)] == [(later - earlier) & MASK]
    for i, t in enumerate(ticks):
        assert out[("T", i)] == [exact_ticks_to_mm(t)] == [lib.twr_ticks_to_mm(t)], t
