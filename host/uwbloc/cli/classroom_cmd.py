"""`uwbloc classroom --sim N`: a whole course on one machine: the teacher with its dashboard, N
student stations (one process each) and N simulated Crazyflies, on loopback with multicast off."""
from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from uwbloc.fileio import check_paths, write_json
from uwbloc.limits import MAX_RUN_S, MAX_STUDENTS

from .bounds import count, seconds
from .errors import UserError
from .signals import terminate_as_interrupt



def add_parser(sub: Any) -> None:
    p = sub.add_parser("classroom", help="a simulated course on one machine: teacher, N students, dashboard",
                       description="Start the teacher (bus router, UWB manager, simulated motion capture, dashboard), "
                                   "self-localize the simulated room's anchors, move them into the motion-capture "
                                   "frame and allow UWB (as a teacher would on the dashboard), then start N student "
                                   "stations, each in its own process flying its own simulated Crazyflie; every "
                                   "other student selects UWB. Prints the dashboard's URL, a status line every few "
                                   "seconds, and at the end what reached the teacher: poses, losses, latency, the "
                                   "teacher's CPU and the dashboard's update rate.")
    p.add_argument("--sim", type=count(1, MAX_STUDENTS), required=True, metavar="N",
                   help=f"simulated students (1-{MAX_STUDENTS})")
    p.add_argument("--duration", type=seconds(MAX_RUN_S), metavar="S", help="run S seconds once every station flies "
                                                               "(default: until Ctrl-C)")
    p.add_argument("--http", metavar="HOST:PORT", default="127.0.0.1:8080",
                   help="the dashboard (default 127.0.0.1:8080)")
    p.add_argument("--json", metavar="FILE", help="write the figures as JSON ('-' for stdout)")
    p.add_argument("--state", metavar="DIR", help="keep the teacher's files, scenarios and station logs in DIR "
                                                  "(default: a temporary directory, removed at the end)")
    p.add_argument("--anchor-off", action="append", default=[], metavar="ID:FROM:TO",
                   help="switch anchor ID off from FROM to TO seconds after the start, in every copy of the room "
                        "(the dashboard shows its health as the stations report it; repeatable)")
    p.add_argument("--no-setup", action="store_true", help="start with no anchor positions and UWB not allowed: "
                                                           "do the localisation tab by hand")
    p.add_argument("--quiet", action="store_true", help="no status lines")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from uwbloc.classroom.dashboard.server import parse_http
    from uwbloc.classroom_sim.session import SimClassroom
    from uwbloc.classroom_sim.world import ONE_ARENA_EACH

    check_paths({}, {"--json": args.json}, {"--state": args.state})
    http = parse_http(args.http)
    anchors_off = tuple(_anchor_off(text) for text in args.anchor_off)
    directory = Path(args.state) if args.state else Path(tempfile.mkdtemp(prefix="uwbloc-classroom-"))
    figures: dict[str, Any] = {}
    try:
        with terminate_as_interrupt(), SimClassroom(args.sim, directory, http, anchors_off=anchors_off) as room:
            teacher = room.start_teacher()
            print(f"uwbloc classroom: {args.sim} simulated student station(s), one process each; teacher's bus "
                  f"on {room.endpoint} (loopback, multicast off)")
            print(f"note: {ONE_ARENA_EACH}")
            if not args.no_setup:
                for line in room.setup_room():
                    print(f"teacher: {line}")
            room.spawn_students()
            print(f"dashboard: {room.url}")
            for c in room.world.crazyflies:
                key = teacher.secrets.station_keys[c.entry.name]
                print(f"  {c.entry.name}: {c.trajectory.kind} at {c.trajectory.center}, selects "
                      f"{'UWB' if c.use_uwb else 'motion capture'}; page {room.dashboard.url}/student/"  # type: ignore[union-attr]
                      f"{c.entry.name}#key={key}")
            sys.stdout.flush()
            started = room.wait_flowing(60.0)
            if started is None:
                raise UserError(f"the stations did not all start within 60 s (logs in {directory / 'logs'}; "
                                "--state DIR keeps them)")
            print(f"every station flies ({started:.1f} s after start)")
            figures = room.measure(args.duration, None if args.quiet else lambda t: _status(room, t))
            reports = room.stop_students()
            time.sleep(0.5)  # the last poses in flight reach the teacher
            figures["delivery"] = _delivery(room, reports)
            figures["students_report"] = reports
            figures["note"] = ONE_ARENA_EACH
            print(_summary(figures))
            write_json(args.json, figures)
    finally:
        if not args.state:
            shutil.rmtree(directory, ignore_errors=True)
    return 130 if figures.get("interrupted") else 0


def _anchor_off(text: str) -> tuple[int, float, float]:
    from uwbloc.scenario import load_scenario

    parts = text.split(":")
    try:
        anchor, lo, hi = int(parts[0]), float(parts[1]), float(parts[2])
        if len(parts) != 3 or not 0 <= lo < hi:
            raise ValueError
    except (ValueError, IndexError):
        raise UserError(f"--anchor-off {text!r}: expected ID:FROM:TO, e.g. 3:20:30 (anchor 3 off from 20 s to "
                        "30 s)") from None
    room = load_scenario(None).anchors
    if anchor not in room:
        raise UserError(f"--anchor-off {text!r}: the simulated room has anchors {', '.join(map(str, room.ids))}, "
                        f"not {anchor}")
    return anchor, lo, hi


def _status(room: Any, t: float) -> None:
    if int(t) % 5 != 0:
        return
    s = room.snapshot()
    students = s["students"]
    up = sum(1 for v in students.values() if v["connected"])
    by = {"uwb": 0, "mocap": 0, "none": 0}
    for v in students.values():
        by[v["source"]] = by.get(v["source"], 0) + 1
    rate = sum(v["pose_rate_hz"] for v in students.values())
    p99 = max((v["latency_p99_ms"] or 0.0) for v in students.values()) if students else 0.0
    print(f"t={t:5.0f} s  {up}/{len(students)} stations  {by['uwb']} on UWB, {by['mocap']} on motion capture, "
          f"{by['none']} without  {rate:5.0f} poses/s  worst p99 latency {p99:.1f} ms", file=sys.stderr)


def _delivery(room: Any, reports: dict[str, dict[str, Any]]) -> dict[str, Any]:
    out = {}
    for name, rep in reports.items():
        view = room.teacher.room.stations.get(name)
        got = view.received if view is not None else 0
        sent = rep.get("published")
        out[name] = {"published": sent, "received": got, "lost": None if sent is None else sent - got}
    return out


def _summary(f: dict[str, Any]) -> str:
    lat, dash = f["latency_ms"], f["dashboard"]
    lost = sum(d["lost"] or 0 for d in f["delivery"].values())
    sent = sum(d["published"] or 0 for d in f["delivery"].values())
    lines = [f"over {f['window_s']:.1f} s: {f['poses_received']} poses reached the teacher, {f['poses_lost']} lost "
             f"(sequence gaps); whole run: {sent} published, {lost} not received",
             f"student -> teacher latency: p50 {lat['p50']} ms, p99 {lat['p99']} ms, max {lat['max']} ms",
             f"teacher CPU: {f['teacher_cpu_core_share']:.1%} of one core"
             + (f" (of which the simulated motion capture {f['simulated_mocap_cpu_core_share']:.1%})"
                if f.get("simulated_mocap_cpu_core_share") is not None else ""),
             f"dashboard: {dash.get('updates_per_s', 0)} updates/s over the WebSocket"
             + (f" ({dash['error']})" if "error" in dash else "")]
    for cf, s in f["students"].items():
        lines.append(f"  {cf}: {s['received']} poses ({s['rate_hz']}/s), lost {s['lost']}, "
                     f"latency p50 {s['latency_ms']['p50']} / p99 {s['latency_ms']['p99']} ms")
    return "\n".join(lines)
