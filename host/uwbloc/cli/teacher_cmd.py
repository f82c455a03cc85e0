"""`uwbloc teacher`: the teacher computer of a course (seed ch. 4): the bus's router, the
UWBManager, the registry, the motion capture and the dashboard."""
from __future__ import annotations

import argparse
import logging
import sys
import time
from pathlib import Path
from typing import Any

from uwbloc.fileio import check_paths, write_json
from uwbloc.limits import MAX_RUN_S

from .bounds import seconds
from .errors import UserError
from .signals import terminate_as_interrupt


def add_parser(sub: Any) -> None:
    p = sub.add_parser("teacher", help="the teacher computer: bus router, UWB manager, registry, dashboard",
                       description="Run the classroom's teacher: a Zenoh router the student stations connect to "
                                   "(each with its station key), the UWBManager (anchor positions, uwb_allowed, "
                                   "calibrated), the registry of Crazyflies, the motion-capture relay and the web "
                                   "dashboard (localisation tab, room, stations). Write calls on the dashboard need "
                                   "the teacher token, created at the first start and printed once.")
    p.add_argument("--state", metavar="DIR", help="the teacher's files: token, station keys, registry, UWB state "
                                                  "(default: $XDG_STATE_HOME/uwbloc/teacher)")
    p.add_argument("--registry", metavar="FILE", help="the registry of Crazyflies (default: DIR/registry.yaml)")
    p.add_argument("--register", action="append", default=[], metavar="NAME=URI",
                   help="add a Crazyflie to the registry, e.g. cf1=radio://0/80/2M/E7E7E7E701 (repeatable)")
    p.add_argument("--anchors", metavar="FILE", help="load this anchors file at start (Load Anchor File)")
    p.add_argument("--mocap", metavar="TYPE:HOST", help="motion capture: vicon:HOST, optitrack:HOST, qualisys:HOST, "
                                                        "vrpn:HOST, or mock:NAME(x,y,z,qw,qx,qy,qz);...")
    p.add_argument("--base-station", metavar="DEV", help="the base station's serial port, for the Run button "
                                                          "(self-localization)")
    p.add_argument("--listen", metavar="ENDPOINT", default=None,
                   help="the bus endpoint the students connect to (default tcp/0.0.0.0:7447)")
    p.add_argument("--scouting", action="store_true", help="answer multicast scouting (students may omit --teacher)")
    p.add_argument("--http", metavar="HOST:PORT", default="127.0.0.1:8080",
                   help="the dashboard (default 127.0.0.1:8080; 0.0.0.0:8080 to let student computers open their page)")
    p.add_argument("--duration", type=seconds(MAX_RUN_S), metavar="S",
                   help="stop after S seconds (default: until Ctrl-C)")
    p.add_argument("--json", metavar="FILE", help="write the last state as JSON when it stops")
    p.add_argument("--quiet", action="store_true", help="no status lines")
    p.set_defaults(func=run)


def _register(registry: Any, items: list[str]) -> None:
    from uwbloc.classroom.registry import Crazyflie, RegistryError, check_uri

    for item in items:
        name, sep, uri = item.partition("=")
        if not sep or not uri.startswith("radio://"):
            raise UserError(f"--register {item!r}: expected NAME=radio://0/80/2M/ADDRESS")
        address = uri.rstrip("/").rsplit("/", 1)[-1].upper().rjust(10, "0")
        entry = Crazyflie(address, name, check_uri(uri, address, f"--register {name}"))
        existing = registry.find(name)
        if existing is not None:
            if existing.uri != entry.uri:
                raise RegistryError(f"--register {name}: already registered as {existing.uri}")
            continue
        registry.add(entry)


def run(args: argparse.Namespace) -> int:
    from uwbloc.anchors import load_anchors
    from uwbloc.classroom.bus import check_endpoint
    from uwbloc.classroom.calibration import SelfLocalization
    from uwbloc.classroom.credentials import TOKEN_FILE, default_state_dir
    from uwbloc.classroom.dashboard import DashboardServer, create_app
    from uwbloc.classroom.dashboard.server import parse_http
    from uwbloc.classroom.mocap import parse_mocap
    from uwbloc.classroom.registry import Registry
    from uwbloc.classroom.teacher import DEFAULT_LISTEN, Teacher, TeacherConfig

    check_paths({"--anchors": args.anchors, "--registry": args.registry}, {"--json": args.json},
                {"--state": args.state})
    listen = check_endpoint(args.listen or DEFAULT_LISTEN)
    http = parse_http(args.http)
    state = Path(args.state) if args.state else default_state_dir()
    registry_file = Path(args.registry) if args.registry else state / "registry.yaml"
    state.mkdir(parents=True, exist_ok=True)
    _register(Registry.load(registry_file), args.register)
    mocap = parse_mocap(args.mocap) if args.mocap else None
    anchors = load_anchors(args.anchors) if args.anchors else None
    cal = SelfLocalization(args.base_station) if args.base_station else None
    logging.basicConfig(level=logging.WARNING, format="%(message)s", stream=sys.stderr)
    teacher = Teacher(TeacherConfig(state, listen=(listen,), scouting=args.scouting, registry_file=registry_file),
                      mocap=mocap, self_localization=cal)
    if anchors is not None:
        teacher.manager.load_anchors(anchors)
    teacher.start()
    dashboard = None
    interrupted = False
    try:
        with terminate_as_interrupt():
            dashboard = DashboardServer(create_app(teacher), *http).start()
            _hello(teacher, dashboard, listen, registry_file, state / TOKEN_FILE)
            wall0 = time.monotonic()
            next_line = wall0 + 5.0
            while args.duration is None or time.monotonic() - wall0 < args.duration:
                time.sleep(0.2)
                if not args.quiet and time.monotonic() >= next_line:
                    next_line += 5.0
                    print(_status_line(teacher.snapshot()), file=sys.stderr)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        snap = teacher.snapshot()
        if dashboard is not None:
            dashboard.stop()
        teacher.stop()
    write_json(args.json, snap)
    return 130 if interrupted else 0


def _hello(teacher: Any, dashboard: Any, listen: str, registry_file: Path, token_file: Path) -> None:
    names = teacher.registry.names()
    print(f"uwbloc teacher: bus on {listen} (router, access control for {len(names)} stations"
          f"{': ' + ', '.join(names) if names else ''})")
    if not names:
        print("  the registry is empty: add Crazyflies with --register NAME=radio://0/80/2M/ADDRESS "
              f"or in {registry_file}")
    if teacher.secrets.token_created:
        print(f"teacher token (shown once; kept in {token_file}, mode 0600): {teacher.secrets.token}")
        print(f"dashboard: {dashboard.url}/#token={teacher.secrets.token}")
    else:
        print(f"dashboard: {dashboard.url}/  (the teacher token is in {token_file})")
    print(f"station keys: {teacher.secrets.directory / 'stations'}/NAME.key; on each student computer: "
          f"uwbloc student --cf NAME --key NAME.key --teacher {listen.replace('0.0.0.0', 'THIS_HOST')}")
    st = teacher.manager.state
    print(f"UWB state: {len(st.anchors)} anchors ({st.anchor_source}), uwb_allowed {st.uwb_allowed}, "
          f"calibrated {st.calibrated}")
    sys.stdout.flush()


def _status_line(snap: dict[str, Any]) -> str:
    students = snap["students"]
    up = [cf for cf, s in students.items() if s["connected"]]
    rate = sum(s["pose_rate_hz"] for s in students.values())
    mocap = snap.get("mocap")
    m = f"mocap {mocap['rate_hz']:.0f} frames/s" if mocap else "no mocap"
    refused = sum(snap["refused"].values())
    return (f"{len(up)}/{len(students)} stations connected, {rate:.0f} poses/s, {m}, "
            f"uwb_allowed {snap['uwb_allowed']}, {refused} refused")
