"""`uwbloc run`: the host daemon, in real time, against a Crazyflie (or the simulated one)."""
from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path
from typing import Any

from uwbloc.anchors import AnchorSet, load_anchors, save_anchors
from uwbloc.bounded import DEFAULT_CAPACITY, release_free_memory, resident_mb
from uwbloc.configfile import ConfigError
from uwbloc.fileio import check_paths, write_json
from uwbloc.host_settings import load_host_config
from uwbloc.limits import MAX_RUN_S
from uwbloc.link.cflib_link import ReconnectStopped
from uwbloc.link.transport import LinkError, Transport
from uwbloc.pipeline.pose import Pose
from uwbloc.pipeline.runner import HostPipeline, HostSettings
from uwbloc.pipeline.slots import check_slots
from uwbloc.pipeline.tdoa_runner import TdoaPipeline
from uwbloc.protocol import MAX_SLOTS, PROTO_VERSION
from uwbloc.recording import CsvSink, Recorder
from uwbloc.report import RunRecord, pipeline_metrics, slot_metrics, table

from .bias_note import announce
from .bounds import count, seconds
from .errors import UserError
from .link_log import LinkLog
from .progress import print_event
from .recording_out import prepare_out
from .start_point import add_start_argument, start_point

POSE_COLUMNS = ("t_s", "x_m", "y_m", "z_m", "roll_deg", "pitch_deg", "yaw_deg", "status")


def add_parser(sub: Any) -> None:
    p = sub.add_parser("run", help="the host daemon: poll a Crazyflie, publish poses",
                       description="Poll a Crazyflie's distance table and attitude every 15 ms, localize and "
                                   "publish timestamped poses; with --mode tdoa its deck listens to TDoA anchors "
                                   "and its TDoA table is polled instead (docs/tdoa.md). URIs: sim:// (an in-process "
                                   "simulated Crazyflie, real time), sim://?fast (the same on simulated time, as fast "
                                   "as it computes), radio://0/80/2M/E7E7E7E7E7 (Crazyradio), udp://127.0.0.1:PORT "
                                   "(cflib's UDP driver, e.g. to `uwbloc sim --serve-udp`).")
    p.add_argument("--uri", required=True, help="sim://, sim://?fast, radio://... or udp://HOST:PORT")
    p.add_argument("--anchors", metavar="FILE", help="anchors file (required except for sim://)")
    p.add_argument("--scenario", metavar="FILE", help="sim:// only: the simulated arena (default: embedded)")
    p.add_argument("--config", metavar="FILE", help="host settings (YAML with a `host:` section)")
    p.add_argument("--mode", choices=("twr", "tdoa"), default="twr",
                   help="twr: the deck ranges the anchors (default); tdoa: it listens to TDoA anchors "
                        "(make -C firmware/anchor ROLE=tdoa) and the host solves from time differences")
    add_start_argument(p, "with --mode tdoa: the take-off point (default: a fix from the data)")
    p.add_argument("--slots", type=count(0, MAX_SLOTS), metavar="M",
                   help=f"TWR time slots of the room, 0-{MAX_SLOTS}: several Crazyflies range in turn "
                        "(docs/multi-tag.md); 0 = none; overrides host.slots")
    p.add_argument("--slot", type=count(0, MAX_SLOTS - 1), metavar="N",
                   help="this Crazyflie's slot, 0 to M-1 (default: the last byte of its radio address modulo M); "
                        "overrides host.slot")
    p.add_argument("--duration", type=seconds(MAX_RUN_S), metavar="S",
                   help=f"stop after S seconds, at most {MAX_RUN_S:g} (default: until Ctrl-C or SIGTERM)")
    p.add_argument("--poses", metavar="FILE", help="stream poses as CSV to FILE ('-' for stdout)")
    p.add_argument("--out", metavar="DIR", help="write a recording of the run into DIR (a new or empty folder)")
    p.add_argument("--force", action="store_true", help="with --out: replace the recording already in DIR")
    p.add_argument("--json", metavar="FILE", help="write the run's metrics as JSON when it ends")
    p.add_argument("--quiet", action="store_true", help="no status lines")
    p.set_defaults(func=run)


SIM_URIS = ("sim://", "sim://?fast")


def _sim_transport(args: argparse.Namespace, fast: bool) -> tuple[Transport, AnchorSet, Any]:
    from uwbloc.scenario import load_scenario
    from uwbloc.sim.arena import Arena
    from uwbloc.sim.link import RealtimeSimTransport, SimTransport

    sc = load_scenario(args.scenario)
    arena = Arena(sc.arena)
    for cf in arena.crazyflies:  # the daemon never reads them: constant memory
        cf.keep_rangings = False
    kind = SimTransport if fast else RealtimeSimTransport
    return kind(arena, sc.link, seed=sc.arena.seed + 1), sc.anchors, arena


def open_uri(args: argparse.Namespace, link_log: LinkLog) -> tuple[Transport, AnchorSet, Any]:
    uri: str = args.uri
    if uri.startswith("sim:"):
        if uri not in SIM_URIS:
            raise UserError(f"--uri {uri}: the simulated Crazyflie is sim:// (real time) or sim://?fast "
                            "(simulated time, as fast as it computes)")
        transport, sim_anchors, arena = _sim_transport(args, fast=uri.endswith("?fast"))
        return transport, load_anchors(args.anchors) if args.anchors else sim_anchors, arena
    if args.scenario:
        raise UserError("--scenario is for --uri sim:// only")
    if not args.anchors:
        raise UserError(f"--anchors FILE is needed with --uri {uri}")
    anchors = load_anchors(args.anchors)
    return link_transport(uri, link_log), anchors, None


def link_transport(uri: str, link_log: LinkLog) -> Transport:
    """radio:// or udp:// through cflib; a lost link (a Crazyflie reboot, a restarted simulator)
    is retried for 30 s, then fatal."""
    from uwbloc.link.cflib_link import CflibTransport, ReconnectingTransport

    # cflib logs every link error with a traceback, uwbloc.link each retry: one line per problem instead
    link_log.install("cflib", silence=("uwbloc.link",))
    return ReconnectingTransport(CflibTransport(uri), retry_for_s=30.0, retry_open=True,
                                 on_event=lambda ev: _link_event(ev, link_log))


def _link_event(ev: Any, link_log: LinkLog) -> None:
    # Each retry is counted with the problem it met; giving up is the run's error line.
    if ev.kind in ("lost", "restored"):
        link_log.problem(f"link {ev.kind}: {ev.message}")


def with_slots(settings: HostSettings, slots: int | None, slot: int | None) -> HostSettings:
    """--slots / --slot over the settings file's host.slots / host.slot."""
    if slots is None and slot is None:
        return settings
    n = slots if slots is not None else settings.slot_count
    try:
        n, slot = check_slots(n, slot, "--")
    except ConfigError as e:
        raise UserError(str(e)) from None
    return dataclasses.replace(settings, slot_count=n, slot=slot)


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
    check_paths({"--anchors": args.anchors, "--scenario": args.scenario, "--config": args.config},
                {"--poses": args.poses, "--json": args.json}, {"--out": args.out})
    _check_mode(args)
    start = start_point(args.start)
    settings = with_slots(load_host_config(args.config), args.slots, args.slot)
    link_log = LinkLog(quiet=args.quiet)
    try:
        return _run(args, settings, start, link_log)
    finally:
        link_log.uninstall()


def _run(args: argparse.Namespace, settings: Any, start: tuple[float, float, float] | None, link_log: LinkLog) -> int:
    if args.force and not args.out:
        raise UserError("--force goes with --out")
    transport, anchors, arena = open_uri(args, link_log)
    bias = announce(anchors, args.anchors)
    if args.out:  # every input read and checked: only now may an older recording go
        prepare_out(args.out, args.force)
    bounded = args.duration is not None and hasattr(transport, "stop_at")
    if bounded:  # a link that does not come up is retried until --duration, no longer
        transport.stop_at = time.monotonic() + args.duration  # type: ignore[attr-defined]
    recorder = None
    if args.out:
        recorder = Recorder(args.out, {"source": f"run {args.uri}", "proto_version": PROTO_VERSION})
        save_anchors(Path(args.out) / "anchors.yaml", anchors)
    poses = _pose_sink(args.poses)
    quiet = args.quiet
    t0 = transport.clock.now()  # status and event lines count from here (the recording keeps the link clock)
    pipeline: HostPipeline | TdoaPipeline
    if args.mode == "tdoa":
        pipeline = TdoaPipeline(transport, anchors, settings, start)
    else:
        pipeline = HostPipeline(transport, anchors, settings, recorder)
        if not quiet:
            pipeline.on_event(lambda e: print_event(e, t0))
    record = RunRecord(capacity=DEFAULT_CAPACITY)

    def truth_at(t: float) -> Any:
        return arena.crazyflie.truth(transport.arena_time(t))[0]  # type: ignore[attr-defined]
    # Scored against the simulator's truth for ranges only: the TDoA bound needs the pairs' rates.
    truth = truth_at if arena is not None and args.mode == "twr" else None
    last_status = time.monotonic()
    wall0 = time.monotonic()
    memory: dict[str, float | None] = {"after_60s": None, "end": None}
    stopped: KeyboardInterrupt | None = None
    link_error: LinkError | None = None
    t_last = t0
    next_trim = t0 + 60.0
    try:
        pipeline.start()
        if bounded:  # connected: the run lasts --duration from here, and reconnecting ends with it
            transport.stop_at = time.monotonic() + args.duration  # type: ignore[attr-defined]
        for pose in pipeline.run(args.duration):
            if poses is not None:
                poses.row(_pose_row(pose))
            record.add(pose.t, pose.position, pose.status, truth(pose.t) if truth else None, pose.covariance)
            t_last = pose.t
            if pose.t >= next_trim:  # once a minute: the heap's freed pages back to the system
                release_free_memory()
                next_trim += 60.0
            if memory["after_60s"] is None and pose.t - t0 >= 60.0:
                memory["after_60s"] = resident_mb()
            if not quiet and time.monotonic() - last_status >= 1.0:
                last_status = time.monotonic()
                p = pose.position
                print(f"t={pose.t - t0:7.1f} s  x {p[0]:6.3f}  y {p[1]:6.3f}  z {p[2]:6.3f} m  "
                      f"{pipeline.stats.update_rate_hz:5.1f} poses/s  {pose.status}", file=sys.stderr)
    except KeyboardInterrupt as e:  # Ctrl-C, or SIGTERM (main.Terminated)
        stopped = e
    except ReconnectStopped as e:  # --duration ended while reconnecting: the run ends as asked
        if pipeline.started:
            print(f"uwbloc run: {e}", file=sys.stderr)
        else:  # it never connected: nothing worked
            link_error = LinkError(f"{args.uri}: no connection in {args.duration:g} s: {e.reason}")
    except LinkError as e:  # the link gave up: what was measured until then still counts
        link_error = e
    finally:
        pipeline.close()
        if poses is not None:
            poses.close()
    memory["end"] = resident_mb()
    metrics: dict[str, Any] = {"source": args.uri, "mode": args.mode, "wall_s": time.monotonic() - wall0,
                               "run_s": t_last - t0}
    sigma = settings.localizer.tdoa.tdoa_std_m if args.mode == "tdoa" else settings.localizer.range_std_m
    metrics.update(pipeline_metrics(pipeline, record, anchors, sigma))
    if isinstance(pipeline, HostPipeline):
        metrics["slots"] = slot_metrics(pipeline.poller.slot_count, pipeline.poller.slot)
    metrics["range_bias"] = bias
    if memory["end"] is not None:
        metrics["memory_mb"] = memory
    if link_log.counts:
        metrics["link_problems"] = link_log.counts
    print(table(metrics, f"uwbloc run: {args.uri}, {metrics['poses']} poses in {metrics['run_s']:.1f} s "
                         f"({metrics['wall_s']:.1f} s of wall time)"))
    repeats = link_log.repeats_line()
    if repeats and not quiet:
        print(repeats, file=sys.stderr)
    write_json(args.json, metrics)
    if recorder is not None:
        recorder.write_json("metrics.json", metrics)
    if link_error is not None:
        raise link_error
    if stopped is not None:
        raise stopped
    return 0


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
