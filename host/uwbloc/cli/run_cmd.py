"""`uwbloc run`: the host daemon, in real time, against a Crazyflie (or the simulated one)."""
from __future__ import annotations

import argparse
import dataclasses
import logging
import sys
import time
from pathlib import Path
from typing import Any

from uwbloc.anchors import AnchorSet, load_anchors, save_anchors
from uwbloc.configfile import ConfigError
from uwbloc.fileio import write_json
from uwbloc.host_settings import load_host_config
from uwbloc.link.transport import Transport
from uwbloc.pipeline.pose import Pose
from uwbloc.pipeline.runner import HostPipeline, HostSettings
from uwbloc.pipeline.slots import check_slots
from uwbloc.pipeline.tdoa_runner import TdoaPipeline
from uwbloc.protocol import PROTO_VERSION
from uwbloc.recording import CsvSink, Recorder
from uwbloc.report import RunRecord, pipeline_metrics, slot_metrics, table

from .bias_note import announce
from .errors import UserError
from .progress import print_event
from .start_point import add_start_argument, start_point

POSE_COLUMNS = ("t_s", "x_m", "y_m", "z_m", "roll_deg", "pitch_deg", "yaw_deg", "status")


def add_parser(sub: Any) -> None:
    p = sub.add_parser("run", help="the host daemon: poll a Crazyflie, publish poses",
                       description="Poll a Crazyflie's distance table and attitude every 15 ms, localize and "
                                   "publish timestamped poses; with --mode tdoa its deck listens to TDoA anchors "
                                   "and its TDoA table is polled instead (docs/tdoa.md). URIs: sim:// (an in-process "
                                   "simulated Crazyflie, real time), radio://0/80/2M/E7E7E7E7E7 (Crazyradio), "
                                   "udp://127.0.0.1:PORT (cflib's UDP driver, e.g. to `uwbloc sim --serve-udp`).")
    p.add_argument("--uri", required=True, help="sim://, radio://... or udp://HOST:PORT")
    p.add_argument("--anchors", metavar="FILE", help="anchors file (required except for sim://)")
    p.add_argument("--scenario", metavar="FILE", help="sim:// only: the simulated arena (default: embedded)")
    p.add_argument("--config", metavar="FILE", help="host settings (YAML with a `host:` section)")
    p.add_argument("--mode", choices=("twr", "tdoa"), default="twr",
                   help="twr: the deck ranges the anchors (default); tdoa: it listens to TDoA anchors "
                        "(make -C firmware/anchor ROLE=tdoa) and the host solves from time differences")
    add_start_argument(p, "with --mode tdoa: the take-off point (default: a fix from the data)")
    p.add_argument("--slots", type=int, metavar="M", help="TWR time slots of the room: several Crazyflies range in "
                                                          "turn (docs/multi-tag.md); 0 = none; overrides host.slots")
    p.add_argument("--slot", type=int, metavar="N", help="this Crazyflie's slot, 0 to M-1 (default: the last byte of "
                                                         "its radio address modulo M); overrides host.slot")
    p.add_argument("--duration", type=float, metavar="S", help="stop after S seconds (default: until Ctrl-C)")
    p.add_argument("--poses", metavar="FILE", help="stream poses as CSV to FILE ('-' for stdout)")
    p.add_argument("--out", metavar="DIR", help="write a recording of the run into DIR")
    p.add_argument("--json", metavar="FILE", help="write the run's metrics as JSON when it ends")
    p.add_argument("--quiet", action="store_true", help="no status lines")
    p.set_defaults(func=run)


def _sim_transport(args: argparse.Namespace) -> tuple[Transport, AnchorSet, Any]:
    from uwbloc.scenario import load_scenario
    from uwbloc.sim.arena import Arena
    from uwbloc.sim.link import RealtimeSimTransport

    sc = load_scenario(args.scenario)
    arena = Arena(sc.arena)
    return RealtimeSimTransport(arena, sc.link, seed=sc.arena.seed + 1), sc.anchors, arena


def open_uri(args: argparse.Namespace) -> tuple[Transport, AnchorSet, Any]:
    uri: str = args.uri
    if uri.startswith("sim://"):
        if uri != "sim://":
            raise UserError(f"--uri {uri}: the simulated Crazyflie is plain sim://")
        transport, sim_anchors, arena = _sim_transport(args)
        return transport, load_anchors(args.anchors) if args.anchors else sim_anchors, arena
    if args.scenario:
        raise UserError("--scenario is for --uri sim:// only")
    if not args.anchors:
        raise UserError(f"--anchors FILE is needed with --uri {uri}")
    anchors = load_anchors(args.anchors)
    return link_transport(uri, args.quiet), anchors, None


def link_transport(uri: str, quiet: bool) -> Transport:
    """radio:// or udp:// through cflib; a lost link (a Crazyflie reboot, a restarted simulator)
    is retried for 30 s, then fatal."""
    from uwbloc.link.cflib_link import CflibTransport, ReconnectingTransport

    logging.getLogger("uwbloc.link").setLevel(logging.ERROR)  # link events are printed below, once
    return ReconnectingTransport(CflibTransport(uri), retry_for_s=30.0, retry_open=True,
                                 on_event=None if quiet else _link_event)


def _link_event(ev: Any) -> None:
    if ev.kind != "attempt_failed":  # retries every backoff step: the outcome is what matters
        print(f"link {ev.kind.replace('_', ' ')}: {ev.message}", file=sys.stderr)


def with_slots(settings: HostSettings, slots: int | None, slot: int | None) -> HostSettings:
    """--slots / --slot over the settings file's host.slots / host.slot."""
    if slots is None and slot is None:
        return settings
    count = slots if slots is not None else settings.slot_count
    try:
        count, slot = check_slots(count, slot, "--")
    except ConfigError as e:
        raise UserError(str(e)) from None
    return dataclasses.replace(settings, slot_count=count, slot=slot)


def _check_mode(args: argparse.Namespace) -> None:
    if args.mode == "tdoa":
        if args.slots is not None or args.slot is not None:
            raise UserError("--slots and --slot are TWR time slots: not with --mode tdoa (the deck only listens)")
        if args.out is not None:
            raise UserError("--out is for --mode twr: the TDoA pipeline records no inputs yet "
                            "(stream the poses with --poses)")
    elif args.start is not None:
        raise UserError("--start is for --mode tdoa (the range localizer starts from a fix)")


def run(args: argparse.Namespace) -> int:
    if args.duration is not None and not args.duration > 0:
        raise UserError(f"--duration must be > 0 seconds, not {args.duration}")
    _check_mode(args)
    start = start_point(args.start)
    settings = with_slots(load_host_config(args.config), args.slots, args.slot)
    transport, anchors, arena = open_uri(args)
    bias = announce(anchors, args.anchors)
    recorder = None
    if args.out:
        recorder = Recorder(args.out, {"source": f"run {args.uri}", "proto_version": PROTO_VERSION})
        save_anchors(Path(args.out) / "anchors.yaml", anchors)
    poses = _pose_sink(args.poses)
    quiet = args.quiet
    pipeline: HostPipeline | TdoaPipeline
    if args.mode == "tdoa":
        pipeline = TdoaPipeline(transport, anchors, settings, start)
    else:
        pipeline = HostPipeline(transport, anchors, settings, recorder)
        if not quiet:
            pipeline.on_event(print_event)
    record = RunRecord()
    def truth_at(t: float) -> Any:
        return arena.crazyflie.truth(transport.arena_time(t))[0]  # type: ignore[attr-defined]
    # Scored against the simulator's truth for ranges only: the TDoA bound needs the pairs' rates.
    truth = truth_at if arena is not None and args.mode == "twr" else None
    last_status = time.monotonic()
    wall0 = time.monotonic()
    interrupted = False
    try:
        for pose in pipeline.run(args.duration):
            if poses is not None:
                poses.row(_pose_row(pose))
            record.add(pose.t, pose.position, pose.status, truth(pose.t) if truth else None, pose.covariance)
            if not quiet and time.monotonic() - last_status >= 1.0:
                last_status = time.monotonic()
                p = pose.position
                print(f"t={time.monotonic() - wall0:7.1f} s  x {p[0]:6.3f}  y {p[1]:6.3f}  z {p[2]:6.3f} m  "
                      f"{pipeline.stats.update_rate_hz:5.1f} poses/s  {pose.status}", file=sys.stderr)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        pipeline.close()
        if poses is not None:
            poses.close()
    metrics: dict[str, Any] = {"source": args.uri, "mode": args.mode, "wall_s": time.monotonic() - wall0}
    sigma = settings.localizer.tdoa.tdoa_std_m if args.mode == "tdoa" else settings.localizer.range_std_m
    metrics.update(pipeline_metrics(pipeline, record, anchors, sigma))
    if isinstance(pipeline, HostPipeline):
        metrics["slots"] = slot_metrics(pipeline.poller.slot_count, pipeline.poller.slot)
    metrics["range_bias"] = bias
    print(table(metrics, f"uwbloc run: {args.uri}, {metrics['poses']} poses in {metrics['wall_s']:.1f} s"))
    write_json(args.json, metrics)
    return 130 if interrupted else 0


class _StdoutSink:
    def __init__(self) -> None:
        import csv
        self._w = csv.writer(sys.stdout)
        self._w.writerow(POSE_COLUMNS)

    def row(self, values: tuple[Any, ...]) -> None:
        self._w.writerow(values)
        sys.stdout.flush()

    def close(self) -> None:
        sys.stdout.flush()


def _pose_sink(target: str | None) -> Any:
    if target is None:
        return None
    if target == "-":
        return _StdoutSink()
    return CsvSink(target, POSE_COLUMNS)


def _pose_row(pose: Pose) -> tuple[Any, ...]:
    p = pose.position

    def f(x: float | None) -> str:
        return "" if x is None else f"{x:.4f}"
    return (f"{pose.t:.4f}", f(p[0]), f(p[1]), f(p[2]), f(pose.roll_deg), f(pose.pitch_deg), f(pose.yaw_deg),
            pose.status)
