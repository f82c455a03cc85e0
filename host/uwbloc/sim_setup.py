"""The set-up before a simulated flight, as a user does it in a real room (scenario `setup:`):
self-localize the anchors through the base station and fly on the result, with its
antenna-delay offsets, instead of the scenario's true positions. The host learns nothing else
about the simulated room.

`calibrate_room` is `uwbloc calibrate --sim` as a function: the production calibration (serial
link, pair statistics, solvers) against the simulated room through a pseudo-terminal."""
from __future__ import annotations

import random
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from uwbloc.anchors import AnchorSet
from uwbloc.calibrate import plausible
from uwbloc.calibrate.link import BaseStationLink, LocalizeRequest, LocalizeRun
from uwbloc.calibrate.pairs import PairFilter
from uwbloc.calibrate.solve import Calibration, CalibrationOptions, calibrate
from uwbloc.scenario import SetupConfig
from uwbloc.sim.arena import ArenaConfig
from uwbloc.sim.serial_link import SerialFaults, SimSerialPort


@dataclass(frozen=True)
class RoomCalibration:
    calibration: Calibration
    run: LocalizeRun
    sim_time_s: float
    true_offsets_m: dict[int, float]  # the simulated anchors' own antenna-delay share (truth)
    impossible: dict[tuple[int, int], int]  # per pair: readings no DW1000 can make, left out


def calibrate_room(arena: ArenaConfig, ids: tuple[int, ...], options: CalibrationOptions, rangings: int = 20,
                   pair_timeout_ms: int = 50, faults: SerialFaults | None = None, baud: int = 115200,
                   timeout: float | None = None,
                   localize: Callable[[BaseStationLink, LocalizeRequest], LocalizeRun] | None = None
                   ) -> RoomCalibration:
    """Self-localize the simulated anchors of `arena` (the same devices `uwbloc sim` flies
    among for its seed). `localize` runs the sequence on the open link (default: plain)."""
    req = LocalizeRequest(random.Random(arena.seed).randrange(1, 256), ids, rangings, pair_timeout_ms,
                          timeout=timeout)
    with SimSerialPort(arena, faults or SerialFaults()) as sim:
        with BaseStationLink.open(sim.path, baud) as link:
            if localize is not None:
                result = localize(link, req)
            else:
                link.check_ready()
                result = link.localize(req, None)
        sim_time = sim.sim_time_s
        if sim.error is not None:
            raise sim.error
        true_offsets = sim.true_offsets_m()
    readings, impossible = plausible.in_range(result.readings)
    return RoomCalibration(calibrate(readings, ids, options), result, sim_time, true_offsets, impossible)


@dataclass(frozen=True)
class HostAnchors:
    anchors: AnchorSet
    offsets_m: dict[int, float]   # antenna-delay offsets the calibration applied (for anchor_offsets_m)
    position_std_m: dict[int, tuple[float, float, float]]  # the calibration's std of each position (x, y, z)
    report: dict[str, Any]        # for the metrics: how the set-up went, against the truth


def host_anchors(cfg: SetupConfig, arena: ArenaConfig) -> HostAnchors:
    """The anchors (and range offsets) the host gets from the set-up step."""
    true = arena.anchors
    if cfg.anchors == "scenario":
        return HostAnchors(true, {}, {}, {"anchors": "scenario"})
    options = CalibrationOptions(pair_filter=PairFilter(), delays=cfg.delays, offset=cfg.offset_m)
    room = calibrate_room(arena, true.ids, options, cfg.rangings)
    cal = room.calibration
    located = AnchorSet(cal.anchors.ids, np.round(cal.anchors.positions, 4))
    errors = {a: float(np.linalg.norm(located.position(a) - true.position(a))) for a in located.ids}
    report = {
        "anchors": "calibrate",
        "anchor_error_m": {str(a): round(e, 4) for a, e in errors.items()},
        "anchor_rms_m": float(np.sqrt(np.mean(np.square(list(errors.values()))))),
        "offsets_m": {str(a): round(v, 4) for a, v in sorted(cal.offsets_applied.items())},
        "position_std_m": {str(a): [round(c, 4) for c in v] for a, v in sorted(cal.position_std_m.items())},
        "delays": cal.delays.note,
        "sim_time_s": round(room.sim_time_s, 3),
        "not_located": {str(a): why for a, why in cal.not_located.items()},
    }
    return HostAnchors(located, dict(cal.offsets_applied), cal.position_std_m, report)
