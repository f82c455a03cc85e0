"""`uwbloc bench classroom`: the simulated course of `uwbloc classroom --sim N` measured against
its targets, then the faults of a course, each timed.

Main window (every station flying): poses lost (sequence gaps at the teacher), student-to-teacher
latency (publication to the teacher's callback, one clock: same machine), the teacher process's
CPU, the dashboard's update rate (a WebSocket client in its own process).
Baseline, measured in the same run under the same load (the stations still flying): raw Zenoh
on a router of its own in the teacher's process, one client process publishing payloads of a
pose's size at 100 Hz: what the bus alone costs, so the classroom's own share of the latency is
the ratio.
Faults: an anchor change reaching every station; a motion-capture dropout falling back to UWB;
a station killed and one frozen, shown as gone; a teacher restart flown through.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

TARGETS = {"poses_lost": 0, "latency_p99_ms": 20.0, "teacher_cpu_core_share": 0.25, "dashboard_hz": 20.0,
           "fault_s": 1.0}
_PAYLOAD = 263  # bytes of an encoded UWB pose

_PUBLISHER = """
import sys, time, struct
from uwbloc.classroom.bus import Bus, BusConfig
bus = Bus(BusConfig(mode="client", connect=(sys.argv[1],), open_wait_s=10.0))
while bus.routers() == 0:
    time.sleep(0.01)
pub = bus.publisher("uwbloc/v1/baseline/ping")
period, n = 1.0 / float(sys.argv[2]), int(float(sys.argv[3]) * float(sys.argv[2]))
t0 = time.monotonic()
for k in range(n):
    time.sleep(max(0.0, t0 + k * period - time.monotonic()))
    pub.put(struct.pack("<d", time.time()).ljust(PAYLOAD, b"x"))
time.sleep(0.2)
bus.close()
""".replace("PAYLOAD", str(_PAYLOAD))


def raw_zenoh_baseline(seconds: float = 8.0, rate_hz: float = 100.0) -> dict[str, Any]:
    import struct

    from uwbloc.classroom.bus import Bus, BusConfig
    from uwbloc.classroom_sim.session import free_port

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    lat: list[float] = []
    with Bus(BusConfig(mode="router", listen=(endpoint,))) as router:
        router.subscribe("uwbloc/v1/baseline/ping",
                         lambda k, p: lat.append((time.time() - struct.unpack("<d", p[:8])[0]) * 1e3))
        subprocess.run([sys.executable, "-c", _PUBLISHER, endpoint, str(rate_hz), str(seconds)], timeout=seconds + 30,
                       check=False, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    a = np.asarray(lat)
    return {"sent": int(seconds * rate_hz), "received": int(a.size),
            "latency_ms": {"p50": round(float(np.percentile(a, 50)), 3) if a.size else None,
                           "p99": round(float(np.percentile(a, 99)), 3) if a.size else None}}


def run(print_fn: Callable[[str], None] = print, students: int = 10, duration_s: float = 60.0,
        directory: Path | None = None) -> dict[str, Any]:
    from uwbloc.classroom_sim import faults
    from uwbloc.classroom_sim.session import SimClassroom

    load0 = os.getloadavg()
    d = directory or Path(tempfile.mkdtemp(prefix="uwbloc-bench-classroom-"))
    out: dict[str, Any] = {"students": students, "duration_s": duration_s, "cores": os.cpu_count(),
                           "load_before": [round(v, 2) for v in load0]}
    with SimClassroom(students, d) as room:
        room.start_teacher()
        room.setup_room()
        room.spawn_students()
        started = room.wait_flowing(120.0)
        if started is None:
            raise RuntimeError(f"the stations did not all fly within 120 s (logs in {d / 'logs'})")
        print_fn(f"classroom: {students} station processes flying after {started:.1f} s; measuring {duration_s:.0f} s "
                 f"(load average before: {load0[0]:.2f} on {os.cpu_count()} cores)")
        m = room.measure(duration_s)
        out["load_during"] = [round(v, 2) for v in os.getloadavg()]
        out["main"] = m
        lat, dash = m["latency_ms"], m["dashboard"]
        print_fn(f"  poses: {m['poses_received']} reached the teacher in {m['window_s']:.0f} s, {m['poses_lost']} lost")
        print_fn(f"  student -> teacher latency: p50 {lat['p50']} ms, p99 {lat['p99']} ms, max {lat['max']} ms")
        print_fn(f"  teacher CPU: {m['teacher_cpu_core_share']:.1%} of one core (simulated motion capture "
                 f"{(m['simulated_mocap_cpu_core_share'] or 0):.1%} of it); stations "
                 f"{np.mean(list(m['student_cpu_core_share'].values())):.1%} of a core each")
        print_fn(f"  dashboard: {dash.get('updates_per_s')} updates/s over the WebSocket (largest gap "
                 f"{dash.get('max_gap_ms')} ms)")
        base = raw_zenoh_baseline()
        out["baseline_raw_zenoh"] = base
        ratio = lat["p99"] / base["latency_ms"]["p99"] if base["latency_ms"]["p99"] else None
        out["latency_p99_vs_raw_zenoh"] = ratio
        print_fn(f"  baseline, raw Zenoh under the same load: p50 {base['latency_ms']['p50']} ms, p99 "
                 f"{base['latency_ms']['p99']} ms ({base['received']}/{base['sent']} received); classroom p99 / raw "
                 f"p99 = {ratio:.2f}" if ratio is not None else "  baseline failed")
        mocap_cf = next(c.entry.name for c in room.world.crazyflies if not c.use_uwb) if students > 1 else "cf1"
        f: dict[str, Any] = {}
        f["anchor_change"] = faults.anchor_change(room)
        print_fn(f"  fault, anchor change: every station on the new anchors after {_s(f['anchor_change']['max_s'])}")
        f["mocap_dropout"] = faults.mocap_dropout(room, mocap_cf, 1.5)
        md = f["mocap_dropout"]
        print_fn(f"  fault, motion capture of {mocap_cf} lost for {md['occluded_s']} s: on UWB after "
                 f"{_s(md['switched_after_s'])} (\"{md['message']}\"), back on motion capture after "
                 f"{_s(md['back_on_mocap_after_s'])}")
        names = [c.entry.name for c in room.world.crazyflies]
        f["vanish_kill"] = faults.vanish(room, names[-1], "kill")
        f["vanish_freeze"] = faults.vanish(room, names[0], "freeze") if len(names) > 1 else None
        print_fn(f"  fault, station {names[-1]} killed: gone after {_s(f['vanish_kill']['gone_after_s'])}"
                 + (f"; {names[0]} frozen: gone after {_s(f['vanish_freeze']['gone_after_s'])}, back by itself "
                    f"{_s(f['vanish_freeze']['back_after_s'])} after it resumed" if f["vanish_freeze"] else ""))
        f["teacher_restart"] = faults.teacher_restart(room, away_s=2.0)
        tr = f["teacher_restart"]
        flown = tr["poses_while_away_and_back"]
        print_fn(f"  fault, teacher away {tr['away_s']} s: every station back {_s(tr['all_back_after_s'])} after the "
                 f"teacher began to start again (the router and dashboard took {_s(tr['teacher_started_s'])}), "
                 f"state kept: {tr['revision_kept']}, poses forwarded meanwhile: min {min(flown.values())}")
        out["faults"] = f
        out["reports"] = room.stop_students()
    checks = [
        ("no pose lost", m["poses_lost"] == TARGETS["poses_lost"]),
        ("latency p99 <= 20 ms", lat["p99"] is not None and lat["p99"] <= TARGETS["latency_p99_ms"]),
        ("teacher CPU <= 25% of a core", m["teacher_cpu_core_share"] <= TARGETS["teacher_cpu_core_share"]),
        ("dashboard >= 20 updates/s", (dash.get("updates_per_s") or 0) >= TARGETS["dashboard_hz"]),
        ("anchor change everywhere within 1 s", _within(f["anchor_change"]["max_s"])),
        ("mocap dropout -> UWB within 1 s, said so", _within(md["switched_after_s"]) and md["fallback_flag"]),
        ("killed station gone within 1 s", _within(f["vanish_kill"]["gone_after_s"])),
        ("frozen station gone within 1 s", f["vanish_freeze"] is None or _within(f["vanish_freeze"]["gone_after_s"])),
        ("teacher restart flown through", tr["revision_kept"] and tr["all_back_after_s"] is not None
         and all(v is not None and v > 0 for v in flown.values())),
    ]
    out["load_after"] = [round(v, 2) for v in os.getloadavg()]
    out["targets"] = {name: ok for name, ok in checks}
    for name, ok in checks:
        print_fn(f"  [{'met' if ok else 'MISSED'}] {name}")
    print_fn(f"  load average during the window: {out['load_during'][0]:.2f} on {os.cpu_count()} cores")
    if directory is None:
        import shutil
        shutil.rmtree(d, ignore_errors=True)
    return out


def _s(v: float | None) -> str:
    return "never" if v is None else f"{v:.3f} s"


def _within(v: float | None) -> bool:
    return v is not None and v <= TARGETS["fault_s"]


if __name__ == "__main__":
    print(json.dumps(run(), indent=2, default=float))
