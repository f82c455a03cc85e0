"""The simulated classroom behind `uwbloc classroom --sim N`: the room, one arena per Crazyflie,
and the motion-capture cameras watching them. It imports the simulator: only the CLI, the
benchmark and the tests import it, never the classroom's production code.

Each station is a process of its own and an arena lives in one process, so each simulated
Crazyflie flies in its own copy of the room: the same anchors, its own trajectory and random seed
(several Crazyflies in one arena, in time slots, is `uwbloc sim --scenario classroom`). The arena's time zero
is one instant on the machine's monotonic clock (`epoch`), shared by every station process and
by the simulated cameras, so the cameras see each Crazyflie where its arena flies it.

The cameras: each arena's true position at 100 Hz with 1 mm (1 sigma) of Gaussian noise per
axis, and the true attitude as a quaternion; a Vicon or OptiTrack system in a course room tracks
a rigid body to well under a millimetre at 100-300 Hz (the vendors' figures), so 1 mm is
conservative. `hide(name, s)` occludes a body for a while (a motion-capture dropout).
"""
from __future__ import annotations

import copy
import math
import random
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from uwbloc.anchors import AnchorSet
from uwbloc.link.transport import Transport
from uwbloc.scenario import Scenario, default_mapping, load_scenario, parse_scenario
from uwbloc.sim.arena import Arena
from uwbloc.sim.attitude import true_attitude
from uwbloc.sim.link import RealtimeSimTransport
from uwbloc.sim.serial_link import SimSerialPort
from uwbloc.sim.trajectory import Trajectory, TrajectoryConfig
from uwbloc.classroom.areas import Area
from uwbloc.classroom.mocap import MocapFrame, RigidBody
from uwbloc.classroom.registry import Crazyflie
from uwbloc.classroom.rotations import quaternion

MOCAP_RATE_HZ = 100.0
MOCAP_NOISE_M = 0.001
ONE_ARENA_EACH = ("each simulated Crazyflie flies in its own copy of the room (same anchors, its own "
                  "trajectory and seed): each station is a process of its own")


@dataclass(frozen=True)
class SimCrazyflie:
    entry: Crazyflie
    scenario_file: Path
    trajectory: TrajectoryConfig
    use_uwb: bool


def _trajectory(i: int, n: int) -> TrajectoryConfig:
    """A different flight for each Crazyflie, spread over the 6 x 6 m room."""
    a = 2 * math.pi * i / max(n, 1)
    ring = 1.6 if n > 1 else 0.0
    frac = (i * 0.618) % 1.0
    return TrajectoryConfig(kind="figure8" if i % 2 == 0 else "circle",
                            center=(round(3.0 + ring * math.cos(a), 3), round(3.0 + ring * math.sin(a), 3),
                                    round(0.7 + 0.9 * frac, 3)),
                            radius_m=round(0.45 + 0.35 * ((i * 0.37) % 1.0), 3),
                            speed_mps=round(0.5 + 0.4 * ((i * 0.29) % 1.0), 3),
                            yaw="follow" if i % 3 == 1 else "fixed")


def _extent(cfg: TrajectoryConfig) -> tuple[tuple[float, ...], tuple[float, ...]]:
    traj = Trajectory(cfg)
    period = traj.length_m / cfg.speed_mps if traj.length_m > 0 else 1.0
    pts = [traj.position_tuple(period * k / 200) for k in range(200)]
    return tuple(min(p[j] for p in pts) for j in range(3)), tuple(max(p[j] for p in pts) for j in range(3))


def area_around(cfg: TrajectoryConfig, margin_m: float) -> Area:
    lo, hi = _extent(cfg)
    return Area((lo[0] - margin_m, lo[1] - margin_m, max(0.0, lo[2] - 0.4)),
                (hi[0] + margin_m, hi[1] + margin_m, hi[2] + 0.4))


class SimWorld:
    """N simulated Crazyflies (cf1..cfN) in the default room, their scenario files in `directory`."""

    def __init__(self, n: int, directory: Path, room: str | None = None,
                 anchors_off: tuple[tuple[int, float, float], ...] = ()) -> None:
        """room: a shipped scenario's name (default: the realistic room); anchors_off: (anchor,
        from_s, to_s) switched off in every copy of the room at once (arena time, on the shared
        epoch), so the stations report the same dead anchor."""
        self.room = load_scenario(room)
        self.directory = directory
        self.epoch = time.monotonic()
        directory.mkdir(parents=True, exist_ok=True)
        base = default_mapping(room or "default")
        self.crazyflies: list[SimCrazyflie] = []
        for i in range(n):
            name = f"cf{i + 1}"
            traj = _trajectory(i, n)
            # the last of three or more gets a box drawn too tight on purpose: the dashboard shows
            # what "outside its flying area" looks like
            tight = n >= 3 and i == n - 1
            area = area_around(traj, -0.15 if tight else 0.3)
            mapping = copy.deepcopy(base)
            mapping["seed"] = 101 + i
            if anchors_off:
                mapping.setdefault("radio", {})["anchor_failures"] = [
                    {"id": a, "from_s": lo, "to_s": hi} for a, lo, hi in anchors_off]
            mapping["trajectory"] = {"kind": traj.kind, "center": list(traj.center), "radius_m": traj.radius_m,
                                     "speed_mps": traj.speed_mps, "yaw": traj.yaw, "yaw_deg": traj.yaw_deg,
                                     "points": []}
            path = directory / f"{name}.yaml"
            path.write_text(f"# simulated Crazyflie {name} of `uwbloc classroom --sim {n}`\n"
                            + yaml.safe_dump(mapping, sort_keys=False))
            parse_scenario(mapping, str(path))  # fail here, not in the station process
            entry = Crazyflie(address=f"E7E7E7E7{i + 1:02X}", name=name, uri="sim://",
                              student=f"student {i + 1}", area=area)
            self.crazyflies.append(SimCrazyflie(entry, path, traj, use_uwb=i % 2 == 0))

    @property
    def anchors(self) -> AnchorSet:
        return self.room.anchors

    def base_station(self) -> SimSerialPort:
        """The room's anchors and base station behind a pseudo-terminal (for the Run button)."""
        return SimSerialPort(self.room.arena)

    def mocap(self, seed: int = 0) -> SimulatedMocap:
        return SimulatedMocap({c.entry.name: c.trajectory for c in self.crazyflies}, self.epoch, seed=seed)


class EpochSimTransport(RealtimeSimTransport):
    """`sim://` whose arena time is `time.monotonic() - epoch`: when the link opens, the arena is
    first run up to now, so every process sharing the epoch sees the same flight at the same time."""

    def __init__(self, arena: Arena, scenario: Scenario, epoch: float) -> None:
        super().__init__(arena, scenario.link, seed=scenario.arena.seed + 1)
        self.epoch = epoch

    def open(self) -> None:
        behind = time.monotonic() - self.epoch
        if behind > self.arena.now:
            self.arena.run_until(behind)
        super().open()


def sim_transport(scenario_file: str | None, epoch: float | None) -> Transport:
    sc = load_scenario(scenario_file)
    arena = Arena(sc.arena)
    if epoch is None:
        return RealtimeSimTransport(arena, sc.link, seed=sc.arena.seed + 1)
    return EpochSimTransport(arena, sc, epoch)


class SimulatedMocap:
    """A MocapSource: the bodies' true poses at `rate_hz`, on the shared epoch."""

    def __init__(self, bodies: dict[str, TrajectoryConfig], epoch: float, rate_hz: float = MOCAP_RATE_HZ,
                 noise_m: float = MOCAP_NOISE_M, seed: int = 0) -> None:
        self.description = f"simulated motion capture ({rate_hz:.0f} Hz, {noise_m * 1e3:g} mm)"
        self._bodies = {name: Trajectory(cfg) for name, cfg in bodies.items()}
        self.epoch, self.period = epoch, 1.0 / rate_hz
        self.noise_m = noise_m
        self._rng = random.Random(seed)
        self._k = 0
        self._hidden: dict[str, float] = {}
        self._paused_until = 0.0
        self._closed = threading.Event()

    def hide(self, name: str, seconds: float) -> None:
        """Occlude one body for `seconds` (it is missing from the frames)."""
        self._hidden[name] = time.monotonic() + seconds

    def pause(self, seconds: float) -> None:
        """No frames at all for `seconds` (the whole system stops)."""
        self._paused_until = time.monotonic() + seconds

    def next_frame(self) -> MocapFrame | None:
        while True:
            now = time.monotonic()
            self._k = max(self._k + 1, int((now - self.epoch) / self.period))  # skip frames we are late for
            due = self.epoch + self._k * self.period
            if self._closed.wait(max(0.0, due - time.monotonic())):
                return None
            if due >= self._paused_until:
                break
        t_arena = due - self.epoch
        unix = time.time() - (time.monotonic() - due)
        g, s = self._rng.gauss, self.noise_m
        bodies = []
        for name, traj in self._bodies.items():
            if self._hidden.get(name, 0.0) > due:
                continue
            x, y, z = traj.position_tuple(t_arena)
            bodies.append(RigidBody(name, (x + g(0, s), y + g(0, s), z + g(0, s)),
                                    quaternion(*true_attitude(traj, t_arena))))
        return MocapFrame(unix, tuple(bodies))

    def close(self) -> None:
        self._closed.set()


def setup_room(teacher: Any, world: SimWorld) -> list[str]:
    """What a teacher does before a course, through the same calls as the dashboard's buttons:
    self-localize the anchors, shift the result into the motion-capture frame (anchor 1 stands at
    its measured place, not at the origin), enable UWB. Returns what it did, line by line."""
    done = []
    st = teacher.calibrate()
    done.append(f"self-localization: {len(st.anchors)} anchors located (revision {st.revision})")
    a1 = world.anchors.position(world.anchors.ids[0])
    located = st.anchors[world.anchors.ids[0]]
    offset = tuple(round(float(a1[j] - located[j]), 3) for j in range(3))
    teacher.apply_offset(offset)
    done.append(f"offset ({offset[0]:+.3f}, {offset[1]:+.3f}, {offset[2]:+.3f}) m applied: anchor 1 where it stands")
    teacher.set_uwb_allowed(True)
    done.append("UWB allowed")
    return done
