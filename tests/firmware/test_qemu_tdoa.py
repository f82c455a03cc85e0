"""The deck's TDoA listener on the real instruction set: tdoa_tag.c and its clock model, table and
pages built for the Cortex-M4F and run under QEMU (mps2-an386, semihosting) over the packets a
tag received in a room of eight TDoA anchors (the scripted air of tests/core, with receive noise,
lost packets and the tag's 40-bit counter wrapping), compared line for line with the host build.
The clock model is exact integer arithmetic; here its 64-bit products and divisions run through
libgcc, so a difference of one bit between the two builds fails the test."""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from ..core.tdoa_air import TICK_HZ, WRAP, Clock
from ..core.tdoa_room import PAN, Room

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent / "qemu"
COMMON = ROOT / "firmware" / "common"
POLL_EVERY = 30  # packets between two host polls: 15 ms of 0.5 ms slots

pytestmark = pytest.mark.skipif(
    shutil.which("arm-none-eabi-gcc") is None or shutil.which("qemu-system-arm") is None,
    reason="needs arm-none-eabi-gcc (with libnewlib-arm-none-eabi) and qemu-system-arm")


def _received(seconds: float) -> list[tuple[bytes, int, int]]:
    """(frame, rx_ts, now_us) of every anchor packet one tag received."""
    room = Room(slot_us=500, noise_ticks=17.5, seed=4)
    room.air.drop = lambda frame, src, dst: room.rng.random() < 0.1
    # the tag's counter wraps 0.2 s into the run
    tag = room.tag((2.0, 3.5, 1.0), clock=Clock(WRAP - round(0.2 * TICK_HZ), 13_000))
    node, engine, got = tag.node, tag.engine, []

    class Recorder:
        def on_event(self, event: int, now_us: int) -> int:
            st = node.state
            if event == 2 and st.rx_valid:  # RADIO_EVENT_PACKET_RECEIVED
                from uwbloc._core import ffi
                got.append((ffi.buffer(st.rx_buf, st.rx_len)[:], int(st.rx_ts), now_us))
            return engine.on_event(event, now_us)  # type: ignore[no-any-return]
    node.engine = Recorder()
    room.run(seconds)
    return got


def _header(frames: list[tuple[bytes, int, int]]) -> str:
    lines = ["#include <stdint.h>", f"#define VECTOR_PAN 0x{PAN:04X}u",
             "struct frame_vector { uint8_t len; uint8_t frame[125]; uint64_t rx_ts; uint64_t now_us; "
             "uint8_t poll_after; };", "static const struct frame_vector frames[] = {"]
    for i, (f, ts, now) in enumerate(frames):
        body = ", ".join(str(b) for b in f)
        lines.append(f"\t{{{len(f)}u, {{{body}}}, {ts}u, {now}u, {int((i + 1) % POLL_EVERY == 0)}u}},")
    return "\n".join(lines + ["};", ""])


def _host(core, frames: list[tuple[bytes, int, int]]) -> list[str]:  # type: ignore[no-untyped-def]
    """The same loop as tdoa_runner.c, on the host build."""
    ffi, lib = core
    from uwbloc.core.engines import NullRadio, _Bound
    bound = _Bound(NullRadio())
    tag = ffi.new("struct tdoa_tag *")
    assert lib.tdoa_tag_init(tag, ffi.new("struct tdoa_tag_config *", {"pan_id": PAN}), bound.radio[0]) == 0
    pkt, reply = ffi.new("struct proto_uwb_tdoa *"), ffi.new("uint8_t[]", 32)
    table = ffi.addressof(tag, "table")
    out = []
    for i, (f, ts, now) in enumerate(frames):
        rc = lib.proto_uwb_tdoa_decode(pkt, f, len(f))
        if rc == 0:
            rc = lib.tdoa_tag_on_packet(tag, pkt, ts, now)
        out.append(f"P {i} {rc} {tag.count.tdoas}")
        if (i + 1) % POLL_EVERY:
            continue
        page = 0
        while True:
            n = lib.tdoa_app_page(table, page, reply, 32, now)
            if n < 0 or reply[0] != 0x85:
                break
            out.append(f"A {i} {page} " + " ".join(f"{b:02x}" for b in ffi.buffer(reply, n)[:]))
            if (page + 1) * 4 >= table.fresh_count:
                break
            page += 1
    for a in tag.anchor:
        if a.used:
            out.append(f"S {a.id} {lib.tdoa_clock_skew_ppb(ffi.addressof(a, 'clock'))} {a.tdoas}")
    return out + ["done"]


def test_tdoa_listener_on_cortex_m4_matches_host(core, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    frames = _received(0.5)
    assert len(frames) > 800 and any(b[1] < a[1] for a, b in zip(frames, frames[1:]))  # the counter wrapped
    (tmp_path / "tdoa_vectors.h").write_text(_header(frames))
    elf = tmp_path / "tdoa_runner.elf"
    srcs = [COMMON / "src" / f"{n}.c" for n in ("tdoa_tag", "tdoa_clock", "tdoa_table", "tdoa_app", "twr")]
    subprocess.run([
        "arm-none-eabi-gcc", "-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16",
        "-std=c11", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wconversion", "-Wshadow", "-Os",
        "--specs=rdimon.specs", "-T", str(HERE / "mps2_an386.ld"),
        "-I", str(tmp_path), "-I", str(COMMON / "include"),
        str(HERE / "startup.c"), str(HERE / "tdoa_runner.c"), *map(str, srcs), "-o", str(elf)], check=True)
    run = subprocess.run(["qemu-system-arm", "-M", "mps2-an386", "-nographic", "-monitor", "none",
                          "-semihosting-config", "enable=on,target=native", "-kernel", str(elf)],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stdout + run.stderr
    arm = [ln for ln in run.stdout.split("\n") if ln]
    host = _host(core, frames)
    tdoas = int(host[len(frames) - 1].split()[3])
    pages = sum(ln.startswith("A ") for ln in host)
    print(f"\nTDoA listener on the Cortex-M4: {len(frames)} packets, {tdoas} TDoA, {pages} pages, "
          f"{len(arm)} lines identical to the host build")
    assert tdoas > 500 and pages > 20
    assert arm == host
