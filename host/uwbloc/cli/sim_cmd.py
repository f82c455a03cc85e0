"""`uwbloc sim`: fly the simulated arena through the whole host pipeline and score it."""
from __future__ import annotations

import argparse
import copy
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
                                   "truth and the Cramer-Rao bound. Without --scenario: the embedded default, a "
                                   "realistic room (6 anchors in 6 x 6 x 3 m, radios with the errors of real "
                                   "DW1000s, the host on anchors from `uwbloc calibrate --sim`, a 30 s figure-8 at "
                                   "1 m); --scenario ideal: the ideal world for maths checks.")
    p.add_argument("--scenario", metavar="FILE", help="scenario YAML (see --print-scenario), or a shipped one by "
                                                      "name: default, ideal (no radio errors, the true anchors), "
                                                      "classroom (four Crazyflies in time slots), "
                                                      "tdoa_classroom (ten listening to TDoA anchors)")
    p.add_argument("--duration", type=seconds(MAX_SIM_S), metavar="S",
                   help=f"simulated seconds, at most {MAX_SIM_S:g} (overrides the scenario); with --serve-udp: "
                        "real seconds (default: until Ctrl-C)")
    p.add_argument("--seed", type=int, metavar="N", help="random seed (overrides the scenario)")
    p.add_argument("--seeds", metavar="LIST", help="fly once per seed (e.g. 1-10 or 1,3,5) and print one line each "
                                                   "and their worst and mean")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="change one scenario key (YAML value), e.g. --set radio.outlier_prob=0.3; repeatable")
    p.add_argument("--slots", type=count(0, MAX_SLOTS), metavar="M",
                   help=f"TWR time slots for every Crazyflie's host, 0-{MAX_SLOTS} (overrides host.slots; 0: none, "
                        "the Crazyflies range at will)")
    p.add_argument("--alone", action="store_true", help="with `tags:`: also fly each Crazyflie with the room to "
                                                        "itself, without slots (ranging, also in a TDoA room), and "
                                                        "report its accuracy against that")
    p.add_argument("--json", metavar="FILE", help="write the metrics as JSON ('-' for stdout)")
    p.add_argument("--out", metavar="DIR", help="write a recording of the run into DIR (a new or empty folder)")
    p.add_argument("--force", action="store_true", help="with --out: replace the recording already in DIR")
    p.add_argument("--anchors", metavar="FILE", help="anchors file the host uses (e.g. from `uwbloc calibrate`); "
                                                     "the simulated anchors stay where the scenario puts them")
    p.add_argument("--config", metavar="FILE",
                   help="host settings (YAML with a `host:` section), replacing the scenario's")
    p.add_argument("--print-scenario", action="store_true",
                   help="print the default scenario (or the shipped one --scenario names) and exit")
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


def parse_seeds(text: str) -> list[int]:
    """'1-10', '1,3,5', '2-4,9' -> seeds."""
    out: list[int] = []
    try:
        for part in text.split(","):
            part = part.strip()
            if "-" in part:
                lo, hi = (int(x) for x in part.split("-", 1))
                if not 0 <= hi - lo < 1000:  # before the list is built: 1-1e18 must not fill the memory
                    raise UserError(f"--seeds: {part!r} is not a range of at most 1000 seeds")
                out += list(range(lo, hi + 1))
            elif part:
                out.append(int(part))
    except ValueError:
        raise UserError(f"--seeds: {text!r} is not a list of seeds (e.g. 1-10 or 1,3,5)") from None
    if not out or len(out) > 1000:
        raise UserError(f"--seeds: {text!r} names no seeds (or more than 1000)")
    return out


def run_seeds(sc: Scenario, seeds: list[int], args: argparse.Namespace) -> int:
    """One flight per seed: a line each (one per Crazyflie with `tags:`), then the worst and the
    mean of the figures."""
    from uwbloc.sim_session import SimSession

    host_anchors = load_anchors(args.anchors) if args.anchors else None
    bias = announce(host_anchors, args.anchors) if host_anchors is not None else None
    rows, scored = [], []
    for seed in seeds:
        run_sc = dataclasses.replace(sc, arena=dataclasses.replace(sc.arena, seed=seed))
        m = SimSession(run_sc, host_anchors=host_anchors).run() | {"range_bias": bias}
        rows.append(m)
        per_tag = m["tags"].items() if sc.multi else [("", m)]
        for name, tm in per_tag:
            scored.append(tm)
            print(seed_line(seed, tm, name), flush=True)
    print(seeds_summary(scored))
    write_json(args.json, {"seeds": seeds, "runs": rows})
    return 0


def seed_line(seed: int, m: dict[str, Any], tag: str = "") -> str:
    label = f"seed {seed:3d}{' ' + tag if tag else ''}"
    if "rmse_m" not in m:
        return f"{label}: no pose scored ({m.get('poses', 0)} poses)"
    ok, r = m["ok"], m["rmse_m"]
    cov = "-" if m.get("coverage_95") is None else f"{m['coverage_95']:.3f}"
    worst_ok = "-" if ok["max_m"] is None else f"{ok['max_m'] * 100:.1f}"
    return (f"{label}: rmse 3d {r['3d'] * 100:5.1f} cm (z {r['z'] * 100:4.1f})  p95 {m['p95_m'] * 100:5.1f}  "
            f"coverage_95 {cov}  ok {ok['poses']}/{m['poses']}, worst ok {worst_ok} cm, {ok['over_limit']} ok beyond "
            f"{ok['limit_m'] * 100:.0f} cm")


def seeds_summary(rows: list[dict[str, Any]]) -> str:
    scored = [m for m in rows if "rmse_m" in m]
    if not scored:
        return "no run was scored"
    rmse = [m["rmse_m"]["3d"] for m in scored]
    cov = [m["coverage_95"] for m in scored if m.get("coverage_95") is not None]
    over = sum(m["ok"]["over_limit"] for m in scored)
    line = f"{len(scored)} runs: rmse 3d mean {100 * sum(rmse) / len(rmse):.1f} cm, worst {100 * max(rmse):.1f} cm"
    if cov:
        line += f"; coverage_95 {min(cov):.3f}-{max(cov):.3f}"
    return line + f"; ok poses beyond {scored[0]['ok']['limit_m'] * 100:.0f} cm: {over}"


def run(args: argparse.Namespace) -> int:
    # The simulator is imported here, not at the top: `uwbloc run` on hardware builds this
    # parser too and must not load it.
    from uwbloc.scenario import SHIPPED, default_text, parse_scenario, read_scenario_mapping, set_key, shipped_name
    from uwbloc.pipeline.runner import HostPipeline
    from uwbloc.sim_session import SimSession, compare_alone

    if args.print_scenario:
        name = shipped_name(args.scenario)
        if name is None:
            raise UserError(f"--print-scenario prints a shipped scenario ({', '.join(SHIPPED)}), not {args.scenario}")
        sys.stdout.write(default_text(name))
        return 0
    if args.print_host_config:
        sys.stdout.write(describe_host())
        return 0
    data, source = read_scenario_mapping(args.scenario)
    if args.set:
        if not isinstance(data, dict):
            raise UserError(f"{source}: a scenario is a mapping")
        data = copy.deepcopy(data)
        for assignment in args.set:
            set_key(data, assignment)
    if args.serve_udp is not None:
        ignored = [name for name, v in (("--out", args.out), ("--json", args.json), ("--anchors", args.anchors),
                                        ("--config", args.config), ("--force", args.force),
                                        ("--slots", args.slots is not None), ("--alone", args.alone),
                                        ("--seeds", args.seeds is not None)) if v]
        if ignored:
            raise UserError(f"--serve-udp serves the simulated Crazyflie only; {', '.join(ignored)}: options of "
                            "the client (`uwbloc run --uri udp://...`)")
        served = apply_overrides(parse_scenario(data, source), None, args.seed)
        if served.arena.mode == "tdoa":  # cflib's side of the deck is its TWR engine (sim/crtp_arena.py)
            raise UserError("--serve-udp serves a TWR room; this scenario has mode: tdoa")
        return serve_udp(served, args.serve_udp, args.duration, args.quiet)
    check_paths({"--scenario": args.scenario, "--anchors": args.anchors, "--config": args.config},
                {"--json": args.json}, {"--out": args.out})
    if args.force and not args.out:
        raise UserError("--force goes with --out")
    sc = apply_overrides(parse_scenario(data, source), args.duration, args.seed)
    if args.seeds is not None:
        if args.seed is not None or args.out:
            raise UserError("--seeds flies several runs: not with --seed or --out")
        return run_seeds(sc, parse_seeds(args.seeds), args)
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
        setup = session.setup_report
        if setup["anchors"] == "calibrate":
            print(f"set-up: anchors self-localized (uwbloc calibrate --sim), {setup['anchor_rms_m'] * 100:.1f} cm "
                  f"RMS from the room's truth; {setup['delays']}", file=sys.stderr)
        for r in session.runs:
            if isinstance(r.pipeline, HostPipeline):  # the TDoA pipeline judges no anchors yet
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
    # the figures of the recording, next to it (uwbloc plot; a TDoA recording has no plots yet)
    if args.out and not args.no_plots and sc.arena.mode != "tdoa":
        from .plot_cmd import plot_recording
        plot_recording(args.out, args.out, listing=False, quiet=args.quiet)
    return 0
