"""Scenario files for the simulated arena (data/default_scenario.yaml documents every key).

`load_scenario(path)` / `parse_scenario(mapping)` validate the whole file and raise
`ConfigError` naming the key path of the first problem (unknown keys included).
"""
from __future__ import annotations

import copy
import dataclasses
import math
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Literal

from uwbloc.anchors import MAX_COORDINATE_M, AnchorFileError, AnchorSet, parse_anchors
from uwbloc.configfile import ConfigError, parse_dataclass
from uwbloc.host_settings import HostSettings, parse_host
from uwbloc.inputs import InputFileError, load_yaml, load_yaml_file
from uwbloc.limits import MAX_SIM_S, MAX_SIM_TAGS
from uwbloc.pipeline.slots import check_slots
from uwbloc.recording import TAG_FOLDER
from uwbloc.sim.arena import (MODES, RADIO_ADDRESS_MAX, AnchorChange, AnchorFailure, ArenaConfig, TagFirmware,
                             TagSpec, TdoaRoom)
from uwbloc.sim.attitude import AttitudeModel
from uwbloc.sim.link import LinkModel
from uwbloc.sim.medium import RadioModel
from uwbloc.sim.trajectory import KINDS, YAW_MODES, TrajectoryConfig

TOP_KEYS = ("duration_s", "seed", "hardware_seed", "mode", "anchors", "trajectory", "tags", "radio", "link",
            "crazyflie", "tdoa", "setup", "host")


@dataclass(frozen=True)
class SetupConfig:
    """The set-up before a flight (`setup:`, run by sim_setup.py): what the host flies on."""
    anchors: Literal["calibrate", "scenario"] = "scenario"  # calibrate: `uwbloc calibrate --sim`'s anchors
    offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)  # calibrate --offset (the reference anchors' height)
    delays: Literal["auto", "per-anchor", "common", "off"] = "auto"  # calibrate --delays
    rangings: int = 20                               # calibrate --rangings


@dataclass(frozen=True)
class Scenario:
    arena: ArenaConfig
    link: LinkModel
    host: HostSettings
    duration_s: float
    source: str
    mapping: dict[str, Any]   # the scenario as read, with defaults filled in (for recordings)
    slots: dict[str, int] = dataclasses.field(default_factory=dict)  # tag name -> the registry's slot
    setup: SetupConfig = SetupConfig()
    pads: dict[str, tuple[float, float, float]] = dataclasses.field(default_factory=dict)  # tag name -> its pad

    @property
    def anchors(self) -> AnchorSet:
        return self.arena.anchors

    @property
    def multi(self) -> bool:
        """The scenario lists its Crazyflies (`tags:`): several pipelines, results per tag."""
        return bool(self.arena.tags)

    def host_for(self, tag: TagSpec) -> HostSettings:
        """The host settings of one Crazyflie's pipeline: the `host:` section, its slot and its
        take-off pad (`start_position_m`, when the tag's entry names one)."""
        host = self.host
        slot = self.slots.get(tag.name)
        if slot is not None:
            host = dataclasses.replace(host, slot=slot)
        pad = self.pads.get(tag.name)
        if pad is not None:
            host = dataclasses.replace(host, localizer=dataclasses.replace(host.localizer, start_position_m=pad))
        return host


# Scenarios shipped with uwbloc, by name (`uwbloc sim --scenario ideal`): data/<name>_scenario.yaml
SHIPPED = ("default", "ideal", "classroom", "tdoa_classroom")


def default_text(name: str = "default") -> str:
    """The text of a shipped scenario."""
    return resources.files("uwbloc.data").joinpath(f"{name}_scenario.yaml").read_text()


def default_mapping(name: str = "default") -> dict[str, Any]:
    mapping: dict[str, Any] = load_yaml(default_text(name), f"{name} scenario")
    return mapping


def shipped_name(path: str | Path | None) -> str | None:
    """The shipped scenario `path` names ("default" for None), or None for a file."""
    if path is None:
        return "default"
    if str(path) in SHIPPED and not Path(path).exists():
        return str(path)
    return None


def load_scenario(path: str | Path | None) -> Scenario:
    """The scenario in `path`, a shipped one by name (`SHIPPED`: default, ideal, classroom,
    tdoa_classroom), or the default when path is None."""
    data, source = read_scenario_mapping(path)
    return parse_scenario(data, source)


def read_scenario_mapping(path: str | Path | None) -> tuple[Any, str]:
    """The scenario's mapping as written (not yet checked) and the name to report it by."""
    name = shipped_name(path)
    if name is not None:
        return default_mapping(name), f"{name} scenario"
    assert path is not None
    p = Path(path)
    try:
        data = load_yaml_file(p, "the scenario")
    except InputFileError as e:
        raise ConfigError(str(e)) from None
    return data, str(p)


def set_key(data: dict[str, Any], assignment: str) -> None:
    """Apply `a.b.c=VALUE` (VALUE read as YAML) to a scenario mapping, in place."""
    key, sep, text = assignment.partition("=")
    parts = [k for k in key.strip().split(".") if k]
    if not sep or not parts:
        raise ConfigError(f"--set {assignment!r}: expected KEY.PATH=VALUE, e.g. radio.outlier_prob=0.3")
    try:
        value = load_yaml(text, f"--set {key.strip()}")
    except InputFileError as e:
        raise ConfigError(str(e)) from None
    node = data
    for k in parts[:-1]:
        child = node.get(k)
        if child is None:
            child = node[k] = {}
        if not isinstance(child, dict):
            raise ConfigError(f"--set {assignment!r}: {k} is not a section")
        node = child
    node[parts[-1]] = value


def _section(d: dict[str, Any], key: str, where: str) -> dict[str, Any]:
    v = d.get(key) or {}
    if not isinstance(v, dict):
        raise ConfigError(f"{where}.{key}: expected a mapping, got {type(v).__name__}")
    return dict(v)


def parse_scenario(data: Any, source: str = "scenario") -> Scenario:
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: a scenario is a mapping of {', '.join(TOP_KEYS)}")
    for key in data:
        if key not in TOP_KEYS:
            raise ConfigError(f"{source}: unknown key {key!r} (known: {', '.join(TOP_KEYS)})")
    if "anchors" not in data:
        raise ConfigError(f"{source}: no `anchors` (a mapping of id -> {{x, y, z}})")
    try:
        anchors = parse_anchors(data["anchors"], f"{source}: anchors")
    except AnchorFileError as e:
        raise ConfigError(str(e)) from None
    if anchors.range_bias is not None:  # the room's true anchors have no calibration to apply
        raise ConfigError(f"{source}: anchors: range_bias belongs in the host's anchors file (--anchors), "
                          "not in the simulated room")
    duration = parse_dataclass(_Top, {k: data[k] for k in ("duration_s", "seed", "hardware_seed", "mode") if k in data},
                               source)
    if not 0 < duration.duration_s <= MAX_SIM_S:
        raise ConfigError(f"{source}.duration_s: must be in (0, {MAX_SIM_S:g}] s")
    if duration.mode not in MODES:
        raise ConfigError(f"{source}.mode: {duration.mode!r} is not one of {', '.join(MODES)}")
    tdoa = _tdoa_room(_section(data, "tdoa", source), len(anchors.ids), f"{source}.tdoa")

    traj = _section(data, "trajectory", source)
    points = traj.pop("points", None) or []
    trajectory = parse_dataclass(TrajectoryConfig, traj, f"{source}.trajectory")
    trajectory = _trajectory_checks(trajectory, points, f"{source}.trajectory")

    radio = _section(data, "radio", source)
    failures = _failures(radio.pop("anchor_failures", None) or [], anchors, f"{source}.radio.anchor_failures")
    changes = _changes(radio.pop("anchor_changes", None) or [], anchors, f"{source}.radio.anchor_changes")
    try:
        radio_model = parse_dataclass(RadioModel, radio, f"{source}.radio")
    except ConfigError:
        raise  # names its own key
    except ValueError as e:  # PhyMode's own checks
        raise ConfigError(f"{source}.radio.phy: {e}") from None
    _radio_checks(radio_model, f"{source}.radio")

    link = parse_dataclass(LinkModel, _section(data, "link", source), f"{source}.link")
    if not 0 <= link.loss_prob < 1:
        raise ConfigError(f"{source}.link.loss_prob: must be in [0, 1)")
    _within(f"{source}.link", link, {"latency_ms": (0, 1000), "jitter_ms": (0, 1000)})

    cf = _section(data, "crazyflie", source)
    for key in cf:
        if key not in ("attitude", "firmware"):
            raise ConfigError(f"{source}.crazyflie.{key}: unknown key (known: attitude, firmware)")
    attitude = parse_dataclass(AttitudeModel, _section(cf, "attitude", f"{source}.crazyflie"),
                               f"{source}.crazyflie.attitude")
    firmware = parse_dataclass(TagFirmware, _section(cf, "firmware", f"{source}.crazyflie"),
                               f"{source}.crazyflie.firmware")
    _within(f"{source}.crazyflie.attitude", attitude, {"noise_deg": (0, 90), "yaw_misalignment_deg": (-180, 180),
                                                       "drift_threshold_dps": (0, 10_000), "drift_gain": (0, 10)})
    _within(f"{source}.crazyflie.firmware", firmware, {"reply_timeout_us": (1, 100_000),
                                                       "ranging_gap_us": (0, 1_000_000),
                                                       "threshold_mm": (0, 65535), "rho_permille": (0, 1000),
                                                       "stale_us": (1, 10_000_000)})

    host = parse_host(_section(data, "host", source), f"{source}.host")
    tags, slots, pads = _tags(data.get("tags"), trajectory, host, duration.duration_s, f"{source}.tags")
    setup_section = _section(data, "setup", source)
    if setup_section.get("delays") is False:  # YAML 1.1 reads a bare `off` as false
        setup_section["delays"] = "off"
    setup = parse_dataclass(SetupConfig, setup_section, f"{source}.setup")
    if not 1 <= setup.rangings <= 255:
        raise ConfigError(f"{source}.setup.rangings: must be in 1-255")
    arena = ArenaConfig(anchors=anchors, trajectory=trajectory, tags=tags, radio=radio_model, attitude=attitude,
                        firmware=firmware, anchor_failures=failures, anchor_changes=changes, seed=duration.seed,
                        hardware_seed=duration.hardware_seed, mode=duration.mode, tdoa=tdoa)
    filled = copy.deepcopy(data)
    filled.setdefault("duration_s", duration.duration_s)
    filled.setdefault("seed", duration.seed)
    filled.setdefault("mode", duration.mode)
    return Scenario(arena, link, host, duration.duration_s, source, filled, slots, setup, pads)


@dataclass(frozen=True)
class _Top:
    duration_s: float = 30.0
    seed: int = 1
    hardware_seed: int | None = None
    mode: str = "twr"


def _tdoa_room(section: dict[str, Any], anchors: int, where: str) -> TdoaRoom:
    """The TDoA anchors' cycle, with tdoa_anchor_init's own limits (32 slots, 15 ms)."""
    room = parse_dataclass(TdoaRoom, section, where)
    slots = room.slot_count or anchors
    if not 300 <= room.slot_us <= 15000 or not anchors <= slots <= 32 or slots * room.slot_us > 15000:
        raise ConfigError(f"{where}: slot_us in 300-15000 us, slot_count 0 (one per anchor) or "
                          f"{anchors}-32, a cycle of at most 15000 us (here {slots} x {room.slot_us} us)")
    return room


@dataclass(frozen=True)
class _Tag:
    name: str = ""
    address: str = ""
    start_s: float = 0.0
    slot: int | None = None
    start_position_m: tuple[float, float, float] | None = None


def radio_address(value: Any, where: str) -> int:
    """A Crazyradio address: an integer, or ten hex digits as cfclient writes them (E7E7E7E701)."""
    if isinstance(value, bool):
        raise ConfigError(f"{where}: {value!r} is not a radio address (five bytes, e.g. E7E7E7E701)")
    if isinstance(value, int):
        n = value
    elif isinstance(value, str) and re.fullmatch(r"(0[xX])?[0-9A-Fa-f]{10}", value.strip()):
        n = int(value.strip().removeprefix("0x").removeprefix("0X"), 16)
    else:
        raise ConfigError(f"{where}: {value!r} is not a radio address (five bytes, e.g. E7E7E7E701)")
    if not 0 <= n <= RADIO_ADDRESS_MAX:
        raise ConfigError(f"{where}: {value!r} does not fit five bytes")
    return n


Pad = tuple[float, float, float]


def _tags(items: Any, default: TrajectoryConfig, host: HostSettings, duration_s: float,
          where: str) -> tuple[tuple[TagSpec, ...], dict[str, int], dict[str, Pad]]:
    """The `tags:` list: {name, address, trajectory, start_s, slot, start_position_m} per
    Crazyflie (start_position_m: its take-off pad, the host's `start_position_m` for it)."""
    if items is None:
        return (), {}, {}
    if not isinstance(items, list) or not items:
        raise ConfigError(f"{where}: expected a list of {{name, address, trajectory}}")
    if len(items) > MAX_SIM_TAGS:
        raise ConfigError(f"{where}: {len(items)} Crazyflies, more than the {MAX_SIM_TAGS} one arena simulates")
    specs: list[TagSpec] = []
    slots: dict[str, int] = {}
    pads: dict[str, Pad] = {}
    for i, item in enumerate(items):
        at = f"{where}[{i}]"
        if not isinstance(item, dict):
            raise ConfigError(f"{at}: expected a mapping {{name, address, trajectory}}")
        item = dict(item)
        traj = item.pop("trajectory", None)
        address = item.pop("address", None)
        t = parse_dataclass(_Tag, item, at)
        if not TAG_FOLDER.match(t.name):
            raise ConfigError(f"{at}.name: {t.name!r} is not a name (letters, digits, _ and -; at most 32)")
        if address is None:
            raise ConfigError(f"{at}.address: the Crazyradio address is needed (e.g. E7E7E7E701)")
        if not 0 <= t.start_s < duration_s:
            raise ConfigError(f"{at}.start_s: {t.start_s!r} is outside [0, duration_s = {duration_s:g}) s")
        trajectory = default
        if traj is not None:
            if not isinstance(traj, dict):
                raise ConfigError(f"{at}.trajectory: expected a mapping")
            traj = dict(traj)
            points = traj.pop("points", None) or []
            trajectory = _trajectory_checks(parse_dataclass(TrajectoryConfig, traj, f"{at}.trajectory"), points,
                                            f"{at}.trajectory")
        spec = TagSpec(t.name, radio_address(address, f"{at}.address"), trajectory, t.start_s)
        for other in specs:
            if other.name.casefold() == spec.name.casefold():  # one folder on a case-blind disk
                raise ConfigError(f"{at}.name: {spec.name!r} is used twice ({other.name!r})")
            if other.address_slot == spec.address_slot:
                raise ConfigError(f"{at}.address: {spec.name} and {other.name} end in the same byte "
                                  f"({spec.address_slot:#04x}): their UWB addresses would be one")
        if t.slot is not None:
            check_slots(host.slot_count, t.slot, f"{at}.")
            slots[spec.name] = t.slot
        if t.start_position_m is not None:
            pads[spec.name] = t.start_position_m
        specs.append(spec)
    return tuple(specs), slots, pads


def _trajectory_checks(t: TrajectoryConfig, points: Any, where: str) -> TrajectoryConfig:
    if t.kind not in KINDS:
        raise ConfigError(f"{where}.kind: {t.kind!r} is not one of {', '.join(KINDS)}")
    if t.yaw not in YAW_MODES:
        raise ConfigError(f"{where}.yaw: {t.yaw!r} is not one of {', '.join(YAW_MODES)}")
    if t.kind != "hover" and not 0.05 <= t.speed_mps <= 5.0:
        raise ConfigError(f"{where}.speed_mps: must be in [0.05, 5] m/s")
    if t.kind in ("circle", "figure8") and not 0.05 <= t.radius_m <= MAX_COORDINATE_M:
        raise ConfigError(f"{where}.radius_m: must be in [0.05, {MAX_COORDINATE_M:g}] m")
    if any(abs(c) > MAX_COORDINATE_M for c in t.center):
        raise ConfigError(f"{where}.center: {list(t.center)} is beyond +-{MAX_COORDINATE_M:g} m (a room, in metres)")
    if not -360 <= t.yaw_deg <= 360:
        raise ConfigError(f"{where}.yaw_deg: must be in [-360, 360] degrees")
    if not 0 <= t.takeoff_m <= 10 or not 0.05 <= t.takeoff_speed_mps <= 5.0:
        raise ConfigError(f"{where}: takeoff_m must be in [0, 10] m and takeoff_speed_mps in [0.05, 5] m/s")
    if not 0 <= t.pad_s <= 60 or not 0.05 <= t.climb_speed_mps <= 5.0:
        raise ConfigError(f"{where}: pad_s must be in [0, 60] s and climb_speed_mps in [0.05, 5] m/s")
    if not isinstance(points, list):
        raise ConfigError(f"{where}.points: expected a list of [x, y, z]")
    pts = []
    for i, p in enumerate(points):
        if not isinstance(p, (list, tuple)) or len(p) != 3:
            raise ConfigError(f"{where}.points[{i}]: expected [x, y, z]")
        try:
            pts.append(parse_dataclass(_Point, {"xyz": list(p)}, f"{where}.points[{i}]").xyz)
        except ConfigError:
            raise ConfigError(f"{where}.points[{i}]: {p!r} is not three finite numbers") from None
        if any(abs(c) > MAX_COORDINATE_M for c in pts[-1]):
            raise ConfigError(f"{where}.points[{i}]: {p!r} is beyond +-{MAX_COORDINATE_M:g} m (a room, in metres)")
    if t.kind == "waypoints" and len(pts) < 2:
        raise ConfigError(f"{where}.points: waypoints need at least 2 points")
    for i in range(1, len(pts)):
        if math.dist(pts[i - 1], pts[i]) < MIN_WAYPOINT_STEP_M:
            raise ConfigError(f"{where}.points[{i}]: the same point as points[{i - 1}] "
                              f"(waypoints at least {MIN_WAYPOINT_STEP_M * 100:g} cm apart)")
    return dataclasses.replace(t, points=tuple(pts))


#: Consecutive waypoints closer than this are one point (the path has no direction there).
MIN_WAYPOINT_STEP_M = 0.01


@dataclass(frozen=True)
class _Point:
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class _Failure:
    id: int = 0
    from_s: float = 0.0
    to_s: float = 1e9


def _anchor_items(items: Any, cls: type, anchors: AnchorSet, where: str, shape: str) -> list[tuple[str, Any]]:
    """A list of per-anchor entries (`id` and more keys): each parsed, its anchor checked."""
    if not isinstance(items, list):
        raise ConfigError(f"{where}: expected a list of {shape}")
    out = []
    for i, item in enumerate(items):
        entry = parse_dataclass(cls, item, f"{where}[{i}]")
        if entry.id not in anchors:
            raise ConfigError(f"{where}[{i}].id: anchor {entry.id} is not among the anchors")
        out.append((f"{where}[{i}]", entry))
    return out


def _failures(items: Any, anchors: AnchorSet, where: str) -> tuple[AnchorFailure, ...]:
    out = []
    for at, f in _anchor_items(items, _Failure, anchors, where, "{id, from_s, to_s}"):
        if not 0 <= f.from_s < f.to_s:
            raise ConfigError(f"{at}: need 0 <= from_s < to_s")
        out.append(AnchorFailure(f.id, f.from_s, f.to_s))
    return tuple(out)


@dataclass(frozen=True)
class _Change:
    id: int = 0
    at_s: float = 0.0
    move_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    bias_m: float = 0.0


def _changes(items: Any, anchors: AnchorSet, where: str) -> tuple[AnchorChange, ...]:
    out = []
    for at, c in _anchor_items(items, _Change, anchors, where, "{id, at_s, move_m: [dx, dy, dz], bias_m}"):
        if c.at_s < 0 or max(abs(v) for v in c.move_m) > 20 or abs(c.bias_m) > 5:
            raise ConfigError(f"{at}: need at_s >= 0, |move_m| <= 20 m, |bias_m| <= 5 m")
        out.append(AnchorChange(c.id, c.at_s, c.move_m, c.bias_m))
    return tuple(out)


def _within(where: str, obj: Any, ranges: dict[str, tuple[float, float]]) -> None:
    """Each named field of obj inside its plausible [lo, hi]: far beyond any real room or radio,
    close enough that the simulation's arithmetic (C integers, times in µs) holds."""
    for key, (lo, hi) in ranges.items():
        v = getattr(obj, key)
        if not lo <= v <= hi:
            raise ConfigError(f"{where}.{key}: {v!r} is outside [{lo:g}, {hi:g}]")


def _radio_checks(m: RadioModel, where: str) -> None:
    probs = {"outlier_prob": m.outlier_prob, "loss_prob": m.loss_prob, "corrupt_prob": m.corrupt_prob}
    for k, v in probs.items():
        if not 0 <= v < 1:
            raise ConfigError(f"{where}.{k}: must be in [0, 1)")
    _within(where, m, {"range_noise_m": (0, 10), "outlier_bias_m": (0, 100), "clock_drift_ppm": (0, 1e6),
                       "antenna_delay_ticks": (0, 65535), "antenna_delay_spread_ticks": (0, 1000),
                       "mcu_latency_us": (0, 10_000), "mcu_jitter_us": (0, 10_000), "coherence_s": (1e-6, 60)})
    if m.clock_drift_ppm > 100:
        raise ConfigError(f"{where}.clock_drift_ppm: must be <= 100 (a DW1000 crystal is within +-20)")
    if m.range_noise_per_m < 0:
        raise ConfigError(f"{where}.range_noise_per_m: must be >= 0")
    if m.noise_tail_dof != 0 and not m.noise_tail_dof > 2:
        raise ConfigError(f"{where}.noise_tail_dof: 0 (Gaussian) or > 2 (a Student t with a finite variance)")
    for key, (lo, hi) in (("antenna_delays.anchor_bias_m", m.antenna_delays.anchor_bias_m),
                          ("antenna_delays.tag_bias_m", m.antenna_delays.tag_bias_m),
                          ("nlos.extra_m", m.nlos.extra_m)):
        if not lo <= hi or max(abs(lo), abs(hi)) > 5:
            raise ConfigError(f"{where}.{key}: [lo, hi] with lo <= hi, within +-5 m")
    n = m.nlos
    if n.extra_m[0] < 0:
        raise ConfigError(f"{where}.nlos.extra_m: an extra path is >= 0")
    for key, v in (("share", n.share), ("anchor_share", n.anchor_share), ("body_share", n.body_share)):
        if not 0 <= v < 1:
            raise ConfigError(f"{where}.nlos.{key}: must be in [0, 1)")
    if not 0 < n.episode_s[0] <= n.episode_s[1]:
        raise ConfigError(f"{where}.nlos.episode_s: [shortest, longest] with 0 < shortest <= longest")
    o = m.orientation
    if n.jitter_m < 0 or not 0 <= o.amplitude_m <= 1 or not 0 <= o.phase_centre_m <= 1:
        raise ConfigError(f"{where}: nlos.jitter_m must be >= 0, orientation.amplitude_m and phase_centre_m "
                          "in [0, 1] m")
