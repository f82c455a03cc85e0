"""The simulated arena: anchors and Crazyflies on one medium, each node running the C core.

Everything is driven by one discrete-event loop in simulated seconds and one seeded RNG, so a
run is reproducible bit for bit for a given seed.
"""
from __future__ import annotations

import math
import random
from collections.abc import Callable
from dataclasses import dataclass, field

from uwbloc.anchors import AnchorSet
from uwbloc.core.engines import AnchorEngine, AnchorSettings, LocalizeSettings, RadioEvent, TagEngine, TagSettings
from uwbloc.core.tdoa_engines import TagNode, TdoaAnchorEngine, TdoaAnchorSettings, TdoaTagSettings
from uwbloc.protocol import (PAN_ID, PARAM_TAG_RANGING_GAP_US, PARAM_TAG_REPLY_TIMEOUT_US, PARAM_TAG_STALE_US,
                             TICK_HZ, AppType, PollKind, anchor_address, tag_address)

from .attitude import AttitudeModel, OnboardAttitude, true_attitude
from .channel import NodeErrors
from .clock import WRAP, DeviceClock
from .events import EventLoop
from .hosts import HostCoroutines
from .medium import Medium, RadioModel, RadioNode
from .trajectory import Trajectory, TrajectoryConfig


_ATTITUDE_POLL = bytes([AppType.POLL, PollKind.ATTITUDE])
_CONFIG_SET = int(AppType.CONFIG_SET)

Vec3 = tuple[float, float, float]


def _fixed(p: Vec3) -> Callable[[float], Vec3]:
    """An anchor's position at any time."""
    return lambda _t: p


@dataclass(frozen=True)
class AnchorFailure:
    anchor_id: int
    from_s: float
    to_s: float


@dataclass(frozen=True)
class AnchorChange:
    """Unannounced, at `at_s`: the anchor is moved by `move_m` and/or its ranges grow by `bias_m`
    (a new obstacle, a bumped stand); the host is not told."""
    anchor_id: int
    at_s: float
    move_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    bias_m: float = 0.0


@dataclass(frozen=True)
class TagFirmware:
    """Settings of the deck firmware's tag engine and distance table; the defaults are the
    engine-parameter table the deck app runs with (protocol/uwbloc.yaml `parameters`)."""
    reply_timeout_us: int = PARAM_TAG_REPLY_TIMEOUT_US
    ranging_gap_us: int = PARAM_TAG_RANGING_GAP_US
    threshold_mm: int = 0          # onboard eq. 5.2 off by default: the host applies it
    rho_permille: int = 1000
    stale_us: int = PARAM_TAG_STALE_US


RADIO_ADDRESS_MAX = (1 << 40) - 1
MODES = ("twr", "tdoa")
# dw1000.c refuses a delayed transmission less than this ahead of its clock (DW1000_TX_MIN_LEAD_US)
DW1000_TX_MIN_LEAD_US = 155


@dataclass(frozen=True)
class TdoaRoom:
    """The TDoA anchors' cycle (`tdoa:` in a scenario; docs/tdoa.md): slot_count slots of
    slot_us each, anchor k of the ascending ids in slot k. The anchor image's build options
    SLOTS and SLOT_US (and SLOT) set the same on hardware; 1000 us is its default."""
    slot_us: int = 1000
    slot_count: int = 0   # 0: one slot per anchor


@dataclass(frozen=True)
class TagSpec:
    """One Crazyflie of the arena: its Crazyradio address (40 bits; the last byte makes its UWB
    address, and by default its time slot) and the path it flies, from power-on at start_s."""
    name: str
    radio_address: int
    trajectory: TrajectoryConfig
    start_s: float = 0.0

    @property
    def address_slot(self) -> int:
        return self.radio_address & 0xFF


@dataclass(frozen=True)
class ArenaConfig:
    anchors: AnchorSet
    trajectory: TrajectoryConfig = field(default_factory=TrajectoryConfig)
    tags: tuple[TagSpec, ...] = ()   # none: one Crazyflie, "crazyflie", flying `trajectory`
    radio: RadioModel = field(default_factory=RadioModel)
    attitude: AttitudeModel = field(default_factory=AttitudeModel)
    firmware: TagFirmware = field(default_factory=TagFirmware)
    anchor_failures: tuple[AnchorFailure, ...] = ()
    anchor_changes: tuple[AnchorChange, ...] = ()
    seed: int = 1
    hardware_seed: int | None = None  # the devices' clocks and antenna delays (None: from seed)
    mode: str = "twr"                 # twr: anchors answer PINGs; tdoa: anchors broadcast, the decks listen
    tdoa: TdoaRoom = field(default_factory=TdoaRoom)

    @property
    def crazyflies(self) -> tuple[TagSpec, ...]:
        """The Crazyflies flown: `tags`, or the one of a scenario without them (UWB address
        slot 0, at the scenario's trajectory)."""
        return self.tags or (TagSpec("crazyflie", 0, self.trajectory),)


@dataclass(frozen=True)
class Ranging:
    """One ranging as the tag logged it: 0 mm is a failed ranging."""
    t: float
    anchor_id: int
    distance_mm: int


class SimCrazyflie:
    """A flying tag: a trajectory, the deck's tag engine on a simulated DW1000, and the
    onboard attitude estimate; it answers app-channel requests like the deck firmware."""

    def __init__(self, arena: Arena, cfg: ArenaConfig, spec: TagSpec, clock: DeviceClock,
                 delays: tuple[float, float]) -> None:
        self.arena = arena
        self.spec = spec
        self.name = spec.name
        self.trajectory = Trajectory(spec.trajectory)
        model = cfg.radio
        address = tag_address(spec.address_slot)
        self.node = RadioNode(arena.medium, spec.name, address, PAN_ID, clock, self.trajectory.position_tuple,
                              delays[0], delays[1], yaw=self.trajectory.yaw_deg)
        arena.register_errors(self.node, is_tag=True)
        fw = cfg.firmware
        # The deck subtracts the nominal antenna delays in software; deviations stay as bias.
        twr = TagSettings(
            pan_id=PAN_ID, address=address, anchor_ids=cfg.anchors.ids,
            reply_timeout_us=fw.reply_timeout_us, antenna_delay_ticks=2 * model.antenna_delay_ticks,
            ranging_gap_us=fw.ranging_gap_us, threshold_mm=fw.threshold_mm, rho_permille=fw.rho_permille,
            stale_us=fw.stale_us)
        self.attitude = OnboardAttitude(self.trajectory, cfg.attitude, arena.rng)
        self.rangings: list[Ranging] = []
        self.keep_rangings = True  # long runs turn this off and watch on_ranging instead (memory)
        self.on_ranging: Callable[[Ranging], None] | None = None
        self._seq = 0
        # external positions (cflib extpos) the host sent: what the onboard estimator would fuse
        self.external_positions = 0
        self.last_external_position: tuple[float, tuple[float, ...]] | None = None  # (arena time, xyz)
        self.tag_node: TagNode | None = None
        if cfg.mode == "tdoa":
            # The deck app's radio side (tag_node.c): the TWR tag at power-on, the TDoA listener
            # once its host's app_config_set says so (TdoaPipeline does).
            self.tag_node = TagNode(self.node, twr, TdoaTagSettings(pan_id=PAN_ID))
            self.node.engine = self.tag_node
            return
        self.engine = TagEngine(self.node, twr)
        self.node.engine = self.engine
        self._table = self.engine.ctx.table  # a view into the engine's struct, read after every event
        self.node.on_delivered = self._log_ranging

    def _log_ranging(self) -> None:
        # The radio's frame filter is off (dw1000.h): a tag listening for the slot schedule
        # hears every frame, not only those the medium addresses to it.
        self.node.hears_all = self.engine.listening
        seq = self._table.seq
        if seq != self._seq:
            self._seq = seq
            anchor, mm, _ = self.engine.last_result
            r = Ranging(self.arena.loop.now, anchor, mm)
            if self.keep_rangings:
                self.rangings.append(r)
            if self.on_ranging is not None:
                self.on_ranging(r)

    def receive_external_position(self, position: tuple[float, ...]) -> None:
        if self.node.powered:
            self.external_positions += 1
            self.last_external_position = (self.arena.loop.now, position)

    def handle_app(self, request: bytes) -> bytes:
        t = self.arena.loop.now
        # The deck reads its attitude estimator only when it is asked for it.
        asks_attitude = request[:2] == _ATTITUDE_POLL
        attitude = self.attitude.sample(t) if asks_attitude else None
        if self.tag_node is not None:
            return self._handle_node(request, round(t * 1e6), attitude)
        reply = self.engine.handle_app(request, round(t * 1e6), attitude)
        if request[:1] == bytes([_CONFIG_SET]):  # as the deck app: the engine re-plans at once
            self.node.deliver(RadioEvent.TIMEOUT)
        return reply

    def _handle_node(self, request: bytes, now_us: int, attitude: tuple[int, int, float, float, float] | None) -> bytes:
        assert self.tag_node is not None
        node = self.node
        was_on = node.state.rx_enabled
        reply = self.tag_node.handle_app(request, now_us, attitude)
        if request[:1] == bytes([_CONFIG_SET]):
            # A new mode restarted the radio inside the request (tag_node_handle), as the deck
            # app does; the node's timer follows the engine's new deadline.
            if node.state.rx_enabled and not was_on:
                node.rx_on_since = self.arena.loop.now
            node.deliver(RadioEvent.TIMEOUT)
        return reply

    def truth(self, t: float) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """Position (m) and attitude (deg) at time t."""
        return self.trajectory.position_tuple(t), true_attitude(self.trajectory, t)


class Arena:
    def __init__(self, cfg: ArenaConfig, crazyflie: bool = True) -> None:
        """crazyflie=False: the anchors alone, for self-localization (`uwbloc calibrate --sim`).
        The anchors draw their clocks and antenna delays first, then each Crazyflie in turn, so
        they are the same devices with or without the Crazyflies for a given seed."""
        self.cfg = cfg
        self.rng = random.Random(cfg.seed)
        # The same devices under every seed when the scenario fixes them (a second flight of the
        # same hardware); else drawn first from the run's own generator.
        self._hardware_rng = random.Random(cfg.hardware_seed) if cfg.hardware_seed is not None else self.rng
        self.loop = EventLoop()
        self.hosts: HostCoroutines | None = None  # hosts running side by side (sim_session, TDoA)
        self.medium = Medium(self.loop, cfg.radio, self.rng)
        self.anchors: dict[int, RadioNode] = {}
        self.anchor_engines: dict[int, AnchorEngine] = {}
        self.tdoa_anchors: dict[int, TdoaAnchorEngine] = {}
        # Self-localization (crazyflie=False) runs the anchors' TWR role: a TDoA room is
        # calibrated before its anchors are switched to broadcasting.
        tdoa = cfg.mode == "tdoa" and crazyflie
        slot_count = cfg.tdoa.slot_count or len(cfg.anchors.ids)
        slots = {aid: k for k, aid in enumerate(sorted(cfg.anchors.ids))}
        for aid, pos in zip(cfg.anchors.ids, cfg.anchors.positions):
            p = (float(pos[0]), float(pos[1]), float(pos[2]))
            node = RadioNode(self.medium, f"anchor {aid}", anchor_address(aid), PAN_ID, self._clock(),
                             self._anchor_place(aid, anchor_address(aid), p),
                             *self._delays())
            if tdoa:
                # The anchor image's TDoA role: the DW1000's antenna-delay registers hold the
                # nominal delays (dw1000.c's default), so its stamps are compensated.
                node.programmed_delay = cfg.radio.antenna_delay_ticks
                node.delayed_tx = True
                node.state.tx_min_lead = round(DW1000_TX_MIN_LEAD_US * 1e-6 * TICK_HZ)
                tdoa_engine = TdoaAnchorEngine(node, TdoaAnchorSettings(
                    pan_id=PAN_ID, address=anchor_address(aid), anchor_id=aid, slot=slots[aid], slot_count=slot_count,
                    slot_us=cfg.tdoa.slot_us))
                node.engine = tdoa_engine
                self.tdoa_anchors[aid] = tdoa_engine
            else:
                # In self-localization an anchor ranges the others as the deck does: the nominal
                # antenna delays subtracted in software.
                engine = AnchorEngine(node, AnchorSettings(pan_id=PAN_ID, anchor_id=aid, localize=LocalizeSettings(
                    antenna_delay_ticks=2 * cfg.radio.antenna_delay_ticks)))
                node.engine = engine
                self.anchor_engines[aid] = engine
            self.register_errors(node, is_tag=False)
            self.medium.add(node)
            self.anchors[aid] = node
        self.crazyflies: list[SimCrazyflie] = []
        for spec in cfg.crazyflies if crazyflie else ():
            cf = SimCrazyflie(self, cfg, spec, self._clock(), self._delays())
            self.medium.add(cf.node, listens=True)
            self.crazyflies.append(cf)
        for node in self.anchors.values():
            node.deliver(RadioEvent.INIT)
        for cf in self.crazyflies:  # each deck starts when its Crazyflie is switched on
            if cf.spec.start_s > 0:
                cf.node.power(False)
                self.loop.at(cf.spec.start_s, cf.node.power, True)
            else:
                cf.node.deliver(RadioEvent.INIT)
        for f in cfg.anchor_failures:
            if f.anchor_id in self.anchors:
                self.loop.at(f.from_s, self._power, (f.anchor_id, False))
                self.loop.at(f.to_s, self._power, (f.anchor_id, True))

    @property
    def crazyflie(self) -> SimCrazyflie:
        """The first Crazyflie (the only one of a scenario without `tags`)."""
        if not self.crazyflies:
            raise AttributeError("this arena was built without Crazyflies")
        return self.crazyflies[0]

    def _anchor_place(self, aid: int, address: int, p: Vec3) -> Callable[[float], Vec3]:
        """The anchor's position as time goes on (it stays put unless a change moves it)."""
        moves = [(c.at_s, c.move_m) for c in self.cfg.anchor_changes if c.anchor_id == aid and any(c.move_m)]
        for c in self.cfg.anchor_changes:
            if c.anchor_id == aid and c.bias_m:
                self.medium.add_bias_step(address, c.at_s, c.bias_m)
        if not moves:
            return _fixed(p)
        at, (dx, dy, dz) = moves[0]
        moved = (p[0] + dx, p[1] + dy, p[2] + dz)
        return lambda t: moved if t >= at else p

    def register_errors(self, node: RadioNode, is_tag: bool) -> None:
        """Draw the node's own radio errors (antenna delay, pattern) into the medium's channel,
        from the hardware's seed: the same device under every flight seed when the scenario
        fixes `hardware_seed`. Anchors are mounted facing the middle of the room."""
        channel = self.medium.channel
        if channel is None:
            return
        facing = 0.0
        if not is_tag:
            here = node.position(0.0)
            centre = self.cfg.anchors.positions.mean(axis=0)
            facing = math.degrees(math.atan2(centre[1] - here[1], centre[0] - here[0]))
        seed = self.cfg.hardware_seed if self.cfg.hardware_seed is not None else self.cfg.seed
        channel.add_node(node.address, NodeErrors.draw(channel.model, seed, node.address, is_tag, facing), is_tag)

    def anchor_errors(self, anchor_id: int) -> NodeErrors | None:
        """The simulated anchor's own radio errors (the truth the metrics compare with)."""
        channel = self.medium.channel
        node = self.anchors.get(anchor_id)
        return channel.nodes.get(node.address) if channel is not None and node is not None else None

    def _clock(self) -> DeviceClock:
        ppm = self.cfg.radio.clock_drift_ppm
        return DeviceClock(self._hardware_rng.randrange(WRAP), self._hardware_rng.uniform(-ppm, ppm))

    def _delays(self) -> tuple[float, float]:
        m = self.cfg.radio
        spread = m.antenna_delay_spread_ticks
        rng = self._hardware_rng
        return (m.antenna_delay_ticks + rng.gauss(0, spread) if spread else float(m.antenna_delay_ticks),
                m.antenna_delay_ticks + rng.gauss(0, spread) if spread else float(m.antenna_delay_ticks))

    def _power(self, arg: tuple[int, bool]) -> None:
        self.anchors[arg[0]].power(arg[1])

    def run_until(self, t: float, stop: Callable[[], bool] | None = None) -> bool:
        """Run the room to t (or until stop holds after an event). Called by a host of
        `hosts` (HostCoroutines), it waits its turn instead: the hosts run side by side."""
        if self.hosts is not None and self.hosts.in_host():
            return self.hosts.wait(t, stop)
        return self.loop.run_until(t, stop)

    @property
    def now(self) -> float:
        return self.loop.now
