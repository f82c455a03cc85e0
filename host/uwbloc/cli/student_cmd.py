"""`uwbloc student`: a student station: the host pipeline on its Crazyflie, the LocalisationServer
(seed 4.1.3, table 4.1) and its pose stream on the classroom's bus."""
from __future__ import annotations

import argparse
import logging
import math
import sys
import time
from typing import Any

from uwbloc.fileio import check_paths, write_json
from uwbloc.limits import MAX_RUN_S

from .bounds import seconds
from .errors import UserError
from .link_log import LinkLog
from .signals import terminate_as_interrupt


def add_parser(sub: Any) -> None:
    p = sub.add_parser("student", help="a student station: fly a Crazyflie of the classroom",
                       description="Run the host pipeline on the Crazyflie NAME (its URI from the teacher's registry "
                                   "unless --uri), take its motion-capture stream from the teacher, and forward one "
                                   "pose stream to the controller from the source table 4.1 allows: UWB when the "
                                   "teacher allows it and --use-uwb (or the student page's tick) selects it, motion "
                                   "capture otherwise. Poses go to uwbloc/v1/student/NAME/pose on the bus "
                                   "(docs/classroom.md).")
    p.add_argument("--cf", required=True, metavar="NAME",
                   help="the Crazyflie's name in the registry (the station's name)")
    p.add_argument("--teacher", metavar="ENDPOINT", help="the teacher's bus endpoint, e.g. tcp/192.168.1.10:7447")
    p.add_argument("--scouting", action="store_true",
                   help="find the teacher by multicast scouting (instead of --teacher)")
    p.add_argument("--key", metavar="FILE", required=True,
                   help="the station's key file (the teacher's stations/NAME.key, mode 0600)")
    p.add_argument("--uri", metavar="URI", help="the Crazyflie's link (default: the registry's): sim://, radio://..., udp://...")
    p.add_argument("--use-uwb", action="store_true", help="select UWB (used while the teacher allows it)")
    p.add_argument("--extpos", action="store_true",
                   help="also send every pose safe to fly on to the Crazyflie's onboard estimator as external "
                        "position (cflib extpos), for controllers that run onboard")
    p.add_argument("--config", metavar="FILE", help="host settings (YAML with a `host:` section)")
    p.add_argument("--scenario", metavar="FILE", help="sim:// only: the simulated arena (default: embedded)")
    p.add_argument("--sim-epoch", type=float, metavar="S",
                   help="sim:// only: the arena's time zero on this machine's monotonic clock (uwbloc classroom "
                        "sets it so that its simulated motion capture sees the same flight)")
    p.add_argument("--duration", type=seconds(MAX_RUN_S), metavar="S",
                   help="stop after S seconds (default: until Ctrl-C)")
    p.add_argument("--json", metavar="FILE", help="write the station's counts as JSON when it stops")
    p.add_argument("--quiet", action="store_true", help="warnings only")
    p.set_defaults(func=run)


def _transport_factory(args: argparse.Namespace) -> Any:
    link_log = LinkLog(quiet=args.quiet)  # one line per link problem, however often the link is reopened

    def make(uri: str) -> Any:
        if uri.startswith("sim://"):
            if uri != "sim://":
                raise UserError(f"--uri {uri}: the simulated Crazyflie is plain sim://")
            from uwbloc.classroom_sim.world import sim_transport
            return sim_transport(args.scenario, args.sim_epoch)
        from .run_cmd import link_transport
        return link_transport(uri, link_log)
    return make


def _settings(args: argparse.Namespace) -> Any:
    from uwbloc.host_settings import load_host_config

    if args.config or args.uri != "sim://":
        return load_host_config(args.config)
    from uwbloc.scenario import load_scenario
    return load_scenario(args.scenario).host


def run(args: argparse.Namespace) -> int:
    from uwbloc.classroom.bus import BusConfig, check_endpoint
    from uwbloc.classroom.credentials import read_private
    from uwbloc.classroom.keys import check_name
    from uwbloc.classroom.student import StudentConfig, StudentRunner

    check_name(args.cf)
    if not args.teacher and not args.scouting:
        raise UserError("--teacher ENDPOINT (e.g. tcp/192.168.1.10:7447) or --scouting is needed")
    if args.teacher:
        check_endpoint(args.teacher)
    check_paths({"--key": args.key, "--config": args.config, "--scenario": args.scenario}, {"--json": args.json})
    if args.sim_epoch is not None and not math.isfinite(args.sim_epoch):
        raise UserError(f"--sim-epoch {args.sim_epoch}: not a time")
    if (args.scenario or args.sim_epoch is not None) and args.uri != "sim://":
        raise UserError("--scenario and --sim-epoch go with --uri sim://")
    if args.uri is not None and not args.uri.startswith("sim://"):
        from uwbloc.link.uri import check_uri
        check_uri(args.uri)
    password = read_private(args.key, f"key of station {args.cf}")
    settings = _settings(args)
    logging.basicConfig(level=logging.WARNING if args.quiet else logging.INFO, format="%(message)s",
                        stream=sys.stderr)
    # a station waits for its teacher as long as it takes (Ctrl-C stops it)
    bus = BusConfig(mode="client", connect=(args.teacher,) if args.teacher else (), scouting=args.scouting,
                    user=args.cf, password=password, open_wait_s=None)
    station = StudentConfig(args.cf, bus, use_uwb=args.use_uwb, extpos=args.extpos)
    runner = StudentRunner(station, _transport_factory(args), settings,
                           uri=args.uri)
    wall0 = time.monotonic()
    interrupted = False
    runner.start()
    try:
        with terminate_as_interrupt():
            next_line = wall0 + 1.0
            while args.duration is None or time.monotonic() - wall0 < args.duration:
                time.sleep(0.1)
                if not args.quiet and time.monotonic() >= next_line:
                    next_line += 1.0
                    print(_status_line(runner, args.cf, time.monotonic() - wall0), file=sys.stderr)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        runner.close()
    summary = _summary(runner, time.monotonic() - wall0)
    write_json(args.json, summary)
    print(f"station {args.cf}: {summary['published']} poses forwarded ({summary['by_source']['uwb']} UWB, "
          f"{summary['by_source']['mocap']} motion capture, {summary['fallback_poses']} as a fallback) in "
          f"{summary['wall_s']:.1f} s")
    return 130 if interrupted else 0


def _status_line(runner: Any, cf: str, t: float) -> str:
    st = runner.status()
    up = runner.bus is not None and runner.bus.routers() > 0
    return (f"t={t:6.1f} s  {cf}  source {st.source}{' (fallback)' if st.fallback else ''}  "
            f"{st.pose_rate_hz:5.1f} poses/s  link {st.link}  {'teacher connected' if up else 'teacher unreachable'}  "
            f"anchors rev {st.uwb_revision}")


def _summary(runner: Any, wall_s: float) -> dict[str, Any]:
    s = runner.server
    pipeline = runner.pipeline
    return {"cf": runner.cf, "wall_s": round(wall_s, 3), "published": runner.published, "by_source": dict(s.by_source),
            "fallback_poses": s.fallback_poses, "outside_poses": s.outside_poses,
            "uwb_pipeline_poses": pipeline.poses if pipeline is not None else 0,
            "uwb_pipeline_ok_poses": pipeline.ok_poses if pipeline is not None else 0,
            "refused": runner.refused.to_dict(), "messages": list(runner.messages)}
