"""`uwbloc sim`: fly the simulated arena through the whole host pipeline and score it."""
from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from typing import TYPE_CHECKING, Any

from uwbloc.anchors import load_anchors
from uwbloc.configfile import ConfigError
from uwbloc.estimate.status import StatusEvent
from uwbloc.fileio import check_paths, write_json
from uwbloc.host_settings import describe_host, load_host_config, read_host_section
from uwbloc.limits import MAX_SIM_S
from uwbloc.pipeline.slots import check_slots
from uwbloc.protocol import MAX_SLOTS

from .bias_note import announce
from .bounds import count, seconds
from .errors import UserError
from .progress import Progress, print_event
from .recording_out import prepare_out

if TYPE_CHECKING:
    from uwbloc.scenario import Scenario


def add_parser(sub: Any) -> None:
    p = sub.add_parser("sim", help="fly the simulated arena and score the localization",
                       description="Fly a simulated Crazyflie among simulated DW1000 anchors, each running the "
                                   "real firmware core, through the host pipeline; print accuracy against ground "
                                   "truth and the Cramer-Rao bound. Without --scenario: the embedded default "
                                   "(6 anchors in a 6 x 6 x 3 m room, a 30 s figure-8 at 1 m).")
    p.add_argument("--scenario", metavar="FILE", help="scenario YAML (see --print-scenario), or a shipped one by "
                                                      "name: classroom (four Crazyflies in time slots)")
    p.add_argument("--duration", type=seconds(MAX_SIM_S), metavar="S",
                   help=f"simulated seconds, at most {MAX_SIM_S:g} (overrides the scenario); with --serve-udp: "
                        "real seconds (default: until Ctrl-C)")
    p.add_argument("--seed", type=int, metavar="N", help="random seed (overrides the scenario)")
    p.add_argument("--slots", type=count(0, MAX_SLOTS), metavar="M",
                   help=f"TWR time slots for every Crazyflie's host, 0-{MAX_SLOTS} (overrides host.slots; 0: none, "
                        "the Crazyflies range at will)")
    p.add_argument("--alone", action="store_true", help="with `tags:`: also fly each Crazyflie with the room to "
                                                        "itself, without slots, and report its accuracy against that")
    p.add_argument("--json", metavar="FILE", help="write the metrics as JSON ('-' for stdout)")
    p.add_argument("--out", metavar="DIR", help="write a recording of the run into DIR (a new or empty folder)")
    p.add_argument("--force", action="store_true", help="with --out: replace the recording already in DIR")
    p.add_argument("--anchors", metavar="FILE", help="anchors file the host uses (e.g. from `uwbloc calibrate`); "
                                                     "the simulated anchors stay where the scenario puts them")
    p.add_argument("--config", metavar="FILE",
                   help="host settings (YAML with a `host:` section), replacing the scenario's")
    p.add_argument("--print-scenario", action="store_true", help="print the default scenario and exit")
    p.add_argument("--print-host-config", action="store_true",
                   help="print every key of the `host:` section with its default")
    p.add_argument("--serve-udp", type=int, metavar="PORT",
                   help="serve the simulated Crazyflie over CRTP/UDP on 127.0.0.1:PORT in real time (for "
                        "`uwbloc run --uri udp://127.0.0.1:PORT` or any cflib client) until --duration or Ctrl-C")
    p.add_argument("--no-plots", action="store_true", help="with --out: no figures (`uwbloc plot` draws them later)")
    p.add_argument("--quiet", action="store_true", help="no progress or status lines")
    p.set_defaults(func=run)


def apply_overrides(sc: Scenario, duration: float | None, seed: int | None) -> Scenario:
    if duration is not None:
        if not 0 < duration <= MAX_SIM_S:
            raise UserError(f"--duration: {duration:g} s is outside (0, {MAX_SIM_S:g}] s of simulated time")
        sc = dataclasses.replace(sc, duration_s=duration)
    if seed is not None:
        sc = dataclasses.replace(sc, arena=dataclasses.replace(sc.arena, seed=seed))
    return sc


def with_slots(sc: Scenario, slots: int) -> Scenario:
    """--slots M for every Crazyflie's host (the recording's scenario says so too)."""
    try:
        check_slots(slots, None, "--")
        for name, slot in sc.slots.items():
            check_slots(slots, slot, f"--slots {slots}: the scenario's tag {name}: ")
    except ConfigError as e:
        raise UserError(str(e)) from None
    host = dict(sc.mapping.get("host") or {}) | {"slots": slots}
    return dataclasses.replace(sc, host=dataclasses.replace(sc.host, slot_count=slots),
                               mapping={**sc.mapping, "host": host})


def _named_events(name: str) -> Any:
    def show(ev: StatusEvent) -> None:
        print(f"t={ev.t:7.2f} s  {name}: {ev.message}", file=sys.stderr)
    return show


def serve_udp(sc: Scenario, port: int, duration: float | None, quiet: bool) -> int:
    """The arena's Crazyflie as a CRTP server on loopback, in real time."""
    from uwbloc.sim.arena import Arena
    from uwbloc.sim.crtp_arena import serve_arena

    if not 0 < port < 65536:
        raise UserError(f"--serve-udp {port}: not a UDP port (1-65535)")
    server = serve_arena(Arena(sc.arena), port)
    server.start()
    if not quiet:
        print(f"serving the simulated Crazyflie on {server.uri} (Ctrl-C to stop)", file=sys.stderr)
    t_end = None if duration is None else time.monotonic() + duration
    try:
        while t_end is None or time.monotonic() < t_end:
            time.sleep(0.05 if t_end is None else min(0.05, max(0.0, t_end - time.monotonic())))
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
    return 0


def run(args: argparse.Namespace) -> int:
    # The simulator is imported here, not at the top: `uwbloc run` on hardware builds this
    # parser too and must not load it.
    from uwbloc.scenario import default_text, load_scenario
    from uwbloc.sim_session import SimSession, compare_alone

    if args.print_scenario:
        sys.stdout.write(default_text())
        return 0
    if args.print_host_config:
        sys.stdout.write(describe_host())
        return 0
    if args.serve_udp is not None:
        ignored = [name for name, v in (("--out", args.out), ("--json", args.json), ("--anchors", args.anchors),
                                        ("--config", args.config), ("--force", args.force),
                                        ("--slots", args.slots is not None), ("--alone", args.alone)) if v]
        if ignored:
            raise UserError(f"--serve-udp serves the simulated Crazyflie only; {', '.join(ignored)}: options of "
                            "the client (`uwbloc run --uri udp://...`)")
        return serve_udp(apply_overrides(load_scenario(args.scenario), None, args.seed), args.serve_udp,
                         args.duration, args.quiet)
    check_paths({"--scenario": args.scenario, "--anchors": args.anchors, "--config": args.config},
                {"--json": args.json}, {"--out": args.out})
    if args.force and not args.out:
        raise UserError("--force goes with --out")
    sc = apply_overrides(load_scenario(args.scenario), args.duration, args.seed)
    if args.config:
        # The recording's meta.json keeps the settings the run used (uwbloc tune starts there).
        sc = dataclasses.replace(sc, host=load_host_config(args.config),
                                 mapping={**sc.mapping, "host": read_host_section(args.config)})
    if args.slots is not None:
        sc = with_slots(sc, args.slots)
    if args.alone and not sc.multi:
        raise UserError("--alone compares the Crazyflies of a scenario with `tags:`; this one flies one")
    host_anchors = load_anchors(args.anchors) if args.anchors else None
    bias = announce(host_anchors, args.anchors) if host_anchors is not None else None
    if args.out:  # every input read and checked: only now may an older recording go
        prepare_out(args.out, args.force, [t.name for t in sc.arena.tags])
    session = SimSession(sc, out=args.out, host_anchors=host_anchors)
    progress = None
    if not args.quiet:
        for r in session.runs:
            r.pipeline.on_event(_named_events(r.name) if sc.multi else print_event)
        bar = Progress("sim", sc.duration_s)

        def progress(done_s: float, total_s: float) -> None:
            bar.update(done_s, f"{done_s / max(bar.elapsed, 1e-9):.0f}x real time")
    metrics = session.run(progress) | {"range_bias": bias}
    if progress is not None:
        bar.done()
    if args.alone:
        compare_alone(sc, metrics)
    print(session.summary(metrics))
    write_json(args.json, metrics)
    if args.out and not args.no_plots:  # the figures of the recording, next to it (uwbloc plot)
        from .plot_cmd import plot_recording
        plot_recording(args.out, args.out, listing=False, quiet=args.quiet)
    return 0
