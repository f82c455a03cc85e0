"""The shared UWB medium: who hears which frame, when, and with which timestamp.

Physics modelled (parameters in `RadioModel`, documented in docs/simulation.md):
- propagation at SPEED_OF_LIGHT_MPS between the nodes' positions at transmit time;
- each DW1000's free-running clock (offset, drift in ppm) stamps the RMARKER of every frame;
- TX and RX antenna delays: true per-device values in the air path, the programmed values
  subtracted by the radio, so an uncalibrated device shows up as a range bias;
- first-path detection jitter on every receive timestamp, scaled so that one DS-TWR range has
  standard deviation sqrt(range_noise_m^2 + (range_noise_per_m * d)^2) at distance d (see
  `rx_jitter_ticks`): Gaussian, or Student t with `noise_tail_dof` degrees of freedom;
- the link errors of real radios (channel.py): antenna-delay errors per node, antenna patterns,
  the received level's bias, NLOS episodes as a Markov process with body shadowing;
- simple outliers: each link is blocked with probability `outlier_prob` per channel coherence
  time; a blocked link's first path arrives `outlier_bias_m` late (a positive range bias);
- frame loss with probability `loss_prob` per frame (preamble not detected: no event);
- bit errors with probability `corrupt_prob` per frame: the 802.15.4 FCS (CRC-16/KERMIT,
  appended and checked with crcmod) fails and the receiver reports RX_FAILED;
- half duplex, receivers that must be listening from the preamble on, collisions (every node
  of a room-sized arena hears every other: two frames overlapping in time destroy each other
  at every receiver; no capture effect), and a frame filter (PAN id and destination address)
  that spares the simulation the events of foreign frames; the firmware's own radios filter in
  software (dw1000.h), so a tag listening for the slot schedule (`hears_all`) hears them all;
- microcontroller latency between a radio event and the next transmission start.
"""
from __future__ import annotations

import math
import random
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from uwbloc.core import ffi
from uwbloc.core.engines import NEVER, RX_AFTER, CRadio, RadioEvent
from uwbloc.protocol import ADDR_BROADCAST, SPEED_OF_LIGHT_MPS, TICK_HZ
from uwbloc.protocol.fcs import fcs_append, fcs_check

from .airtime import AirtimeMeter
from .channel import AntennaDelayModel, Channel, NlosModel, OrientationModel, PowerBiasModel, has_errors
from .clock import WRAP, DeviceClock
from .events import EventLoop
from .phy import PhyMode

M_PER_TICK = SPEED_OF_LIGHT_MPS / TICK_HZ
# Var(DS-TWR tof) = 0.375 * Var(rx stamp): the three receive stamps T2, T4, T6 enter the
# time of flight with weights 1/4, 1/2, 1/4 (equal replies), TX stamps are exact.
TWR_NOISE_GAIN = math.sqrt(0.375)


@dataclass(frozen=True)
class RadioModel:
    range_noise_m: float = 0.05
    outlier_prob: float = 0.02
    outlier_bias_m: float = 0.5
    loss_prob: float = 0.05
    corrupt_prob: float = 0.0
    clock_drift_ppm: float = 10.0           # each crystal's error, uniform in +-this
    antenna_delay_ticks: int = 16436        # nominal TX and RX delay of a DW1000 (64 MHz PRF)
    antenna_delay_spread_ticks: float = 0.0  # std of each device's deviation from nominal
    mcu_latency_us: float = 150.0           # radio event -> next TX start (IRQ, SPI, engine)
    mcu_jitter_us: float = 30.0
    coherence_s: float = 0.003              # how long one NLOS draw holds for a link
    range_noise_per_m: float = 0.0          # jitter growing with distance (std per metre)
    noise_tail_dof: float = 0.0             # Student t degrees of freedom of the jitter (0: Gaussian)
    antenna_delays: AntennaDelayModel = field(default_factory=AntennaDelayModel)
    orientation: OrientationModel = field(default_factory=OrientationModel)
    nlos: NlosModel = field(default_factory=NlosModel)
    power_bias: PowerBiasModel = field(default_factory=PowerBiasModel)
    phy: PhyMode = field(default_factory=PhyMode)

    @property
    def rx_jitter_ticks(self) -> float:
        return self.range_noise_m / TWR_NOISE_GAIN / M_PER_TICK

    def range_std_m(self, distance_m: float, blocked: bool = False) -> float:
        """Std of one DS-TWR ranging at this distance (line of sight, or blocked)."""
        v = self.range_noise_m ** 2 + (self.range_noise_per_m * distance_m) ** 2
        if blocked:
            v += self.nlos.jitter_m ** 2
        return math.sqrt(v)


@dataclass(slots=True)
class _OnAir:
    src: RadioNode
    frame: bytes          # with FCS
    t_start: float
    t_end: float
    collided: bool = False


@dataclass(slots=True)
class _Incoming:
    air: _OnAir
    t_preamble: float     # first energy at the receiver
    rx_ticks: float       # digital RMARKER time on the receiver's clock, before jitter
    jitter_ticks: float   # first-path detection error of this reception


class RadioNode(CRadio):
    """One DW1000 and its microcontroller. The C engine drives the radio through C ops on this
    node's `struct sim_radio` (CRadio); after every engine call the node hands a pending
    transmission to the medium."""

    def __init__(self, medium: Medium, name: str, address: int, pan_id: int, clock: DeviceClock,
                 position: Callable[[float], tuple[float, float, float]], tx_delay_ticks: float, rx_delay_ticks: float,
                 programmed_delay_ticks: int = 0, yaw: Callable[[float], float] | None = None) -> None:
        super().__init__()
        self.medium, self.name, self.address, self.pan_id = medium, name, address, pan_id
        self.clock, self.position = clock, position
        self.yaw = yaw  # heading (deg) of a node that turns (the Crazyflie's deck)
        self.tx_delay_s = tx_delay_ticks / TICK_HZ
        self.rx_delay_s = rx_delay_ticks / TICK_HZ
        self.programmed_delay = programmed_delay_ticks
        self.engine: object = None
        self.on_delivered: Callable[[], None] | None = None  # observer, after each engine call
        self.hears_all = False   # frames for other nodes reach this one too (a listening tag)
        self.powered = True
        self.delayed_tx = False  # the engine may call tx_start_at (a TDoA anchor): see deliver
        self.power_cycles = 0
        self.rx_on_since = 0.0
        self._timer_at: int | None = None  # µs of the pending timer event
        self._timer_gen = 0
        self._deadline = NEVER              # what the engine last asked for
        self.frames_sent = 0
        self.frames_received = 0

    @property
    def rx_on(self) -> bool:
        return bool(self.state.rx_enabled)

    # --- engine plumbing
    def deliver(self, event: RadioEvent) -> None:
        if not self.powered or self.engine is None:
            return
        st = self.state
        was_on = st.rx_enabled
        medium = self.medium
        now = medium.loop.now
        if self.delayed_tx:
            # The radio's clock as the driver reads it when the engine asks for a delayed
            # transmission: after the microcontroller's latency (a start closer than the radio's
            # minimum lead, or past, is refused in sim_radio_tx_start_at as dw1000.c refuses it).
            latency = medium.mcu_latency_s()
            st.now_ts = self.clock.ticks(now + latency)
        deadline = self.engine.on_event(event, round(now * 1e6))  # type: ignore[attr-defined]
        if st.tx_pending:
            st.tx_pending = 0
            st.busy = 1
            frame = ffi.buffer(st.tx_buf, st.tx_len)[:]
            rx_after = bool(st.tx_flags & RX_AFTER)
            if self.delayed_tx and st.tx_delayed:
                medium.transmit_at(self, frame, int(st.tx_at), rx_after)
            else:
                medium.transmit(self, frame, now + (latency if self.delayed_tx else medium.mcu_latency_s()), rx_after)
        elif st.rx_enabled and not was_on:
            self.rx_on_since = now
        if self.on_delivered is not None:
            self.on_delivered()
        self._deadline = deadline
        # One pending timer per node at most: a later deadline waits for the pending one to
        # fire and re-arm (engines push their deadline back on almost every event).
        if deadline != NEVER and (self._timer_at is None or deadline < self._timer_at):
            self._arm(deadline)

    def _arm(self, deadline: int) -> None:
        self._timer_at = deadline
        self._timer_gen += 1
        self.medium.loop.at(deadline * 1e-6, self._on_timer, self._timer_gen)

    def _on_timer(self, generation: int) -> None:
        if generation != self._timer_gen:
            return
        self._timer_at = None
        deadline = self._deadline
        if deadline == NEVER:
            return
        if deadline > round(self.medium.loop.now * 1e6):
            self._arm(deadline)
            return
        self.deliver(RadioEvent.TIMEOUT)

    def power(self, on: bool) -> None:
        """Switch the node off (it neither hears nor sends) or back on (the firmware restarts)."""
        if on == self.powered:
            return
        self.powered = on
        self.power_cycles += 1
        st = self.state
        st.rx_enabled = st.tx_pending = 0
        st.busy = 0 if on else 1
        self._timer_gen += 1
        self._timer_at = None
        self._deadline = NEVER
        if on:
            self.deliver(RadioEvent.INIT)

    # --- medium side
    def _tx_done(self, rx_after: bool) -> None:
        self.frames_sent += 1
        if not self.powered:
            return
        st = self.state
        st.busy = 0
        if rx_after:
            st.rx_enabled = 1
            self.rx_on_since = self.medium.loop.now
        self.deliver(RadioEvent.PACKET_SENT)

    def _frame_end(self, rx: _Incoming) -> None:
        st = self.state
        if not self.powered or not st.rx_enabled or self.rx_on_since > rx.t_preamble or rx.air.collided:
            return
        st.rx_enabled = 0  # the DW1000 leaves receive mode after a frame
        outcome = self.medium.frame_outcome(rx.air.frame)
        if outcome is None:  # preamble not detected: the radio saw nothing
            st.rx_enabled = 1
            return
        # An intact frame passes its FCS by construction; only altered ones need the check.
        if outcome is not rx.air.frame and not fcs_check(outcome):
            self.deliver(RadioEvent.RX_FAILED)
            return
        st.rx_ts = (int(rx.rx_ticks + rx.jitter_ticks) - self.programmed_delay) % WRAP
        n = len(outcome) - 2
        ffi.memmove(st.rx_buf, outcome, n)
        st.rx_len = n
        st.rx_valid = 1
        self.frames_received += 1
        self.deliver(RadioEvent.PACKET_RECEIVED)


class Medium:
    def __init__(self, loop: EventLoop, model: RadioModel, rng: random.Random) -> None:
        self.loop, self.model, self.rng = loop, model, rng
        self.rx_jitter_ticks = model.rx_jitter_ticks
        # range_std_m's terms, for the per-frame hot path: floor^2, per metre, NLOS^2, ticks per metre of std
        self._noise = (model.range_noise_m ** 2, model.range_noise_per_m, model.nlos.jitter_m ** 2,
                       1.0 / TWR_NOISE_GAIN / M_PER_TICK)
        # standard normals drawn in blocks: one numpy call per 4096 frames, not one per frame
        self._normals = np.random.default_rng(rng.getrandbits(64))
        self._block: list[float] = []
        self._tblock: list[float] = []
        self.nodes: list[RadioNode] = []
        self._by_address: dict[int, list[RadioNode]] = {}
        self._listeners: list[RadioNode] = []  # nodes that may hear frames addressed to others
        self._nlos: dict[tuple[int, int], tuple[float, float]] = {}
        self._steps: dict[int, list[tuple[float, float]]] = {}
        self.channel = Channel(model, rng) if has_errors(model) else None
        self._per_distance = model.range_noise_per_m > 0 or self.channel is not None
        dof = model.noise_tail_dof
        self._tail_dof = dof if dof > 2 else 0.0
        self._tail_scale = math.sqrt((dof - 2) / dof) if dof > 2 else 1.0
        self._on_air: list[_OnAir] = []
        self._air_time: dict[int, float] = {}  # frame length -> air time, for this PHY mode
        self._rmarker_s = model.phy.rmarker_s
        self.frames_on_air = 0
        self.collisions = 0
        self.airtime: AirtimeMeter | None = None  # the busy air per second, for runs that report it

    def add(self, node: RadioNode, listens: bool = False) -> RadioNode:
        """listens: the node may switch `hears_all` on (tags, listening for the slot schedule)."""
        self.nodes.append(node)
        self._by_address.setdefault(node.address, []).append(node)
        if listens:
            self._listeners.append(node)
        return node

    def normal(self) -> float:
        if not self._block:
            self._block = self._normals.standard_normal(4096).tolist()
        return self._block.pop()

    def jitter(self) -> float:
        """A unit-variance first-path error: Gaussian or Student t."""
        if not self._tblock:
            if self._tail_dof:
                self._tblock = (self._normals.standard_t(self._tail_dof, 4096) * self._tail_scale).tolist()
            else:
                self._tblock = self._normals.standard_normal(4096).tolist()
        return self._tblock.pop()

    def mcu_latency_s(self) -> float:
        m = self.model
        return max(10.0, m.mcu_latency_us + m.mcu_jitter_us * self.normal()) * 1e-6

    def add_bias_step(self, address: int, at_s: float, bias_m: float) -> None:
        """From at_s on, every range of that node reads bias_m longer (a scenario change)."""
        self._steps.setdefault(address, []).append((at_s, bias_m))

    def step_bias_m(self, a: int, b: int, t: float) -> float:
        total = 0.0
        for addr in (a, b):
            for at, bias in self._steps.get(addr, ()):
                if t >= at:
                    total += bias
        return total

    def link_bias_m(self, a: int, b: int) -> float:
        """Excess path of the a-b link now: NLOS blockage held for one coherence time."""
        key = (a, b) if a < b else (b, a)
        now = self.loop.now
        drawn = self._nlos.get(key)
        if drawn is None or now - drawn[0] > self.model.coherence_s:
            bias = self.model.outlier_bias_m if self.rng.random() < self.model.outlier_prob else 0.0
            drawn = (now, bias)
            self._nlos[key] = drawn
        return drawn[1]

    def frame_outcome(self, on_air: bytes) -> bytes | None:
        """What a receiver gets: None for a lost frame, the bytes (maybe with a flipped bit)."""
        rng = self.rng
        if rng.random() < self.model.loss_prob:
            return None
        if rng.random() < self.model.corrupt_prob:
            bit = rng.randrange(8 * len(on_air))
            corrupted = bytearray(on_air)
            corrupted[bit // 8] ^= 1 << (bit % 8)
            return bytes(corrupted)
        return on_air

    def transmit_at(self, src: RadioNode, frame: bytes, tx_at: int, rx_after: bool) -> None:
        """A delayed transmission (the radio ops' tx_start_at, already checked for lateness):
        the digital RMARKER at device time tx_at (on the 512-tick grid) of the sender's clock,
        so the preamble starts one RMARKER offset earlier; the TX stamp is tx_at plus the
        programmed antenna delay, as the DW1000 reports it."""
        t_rmarker = src.clock.time_of(tx_at, self.loop.now)
        tx_ts = (tx_at + src.programmed_delay) % WRAP
        self.loop.at(t_rmarker - self._rmarker_s, self._start_delayed, (src, src.power_cycles, frame, tx_ts, rx_after))

    def _start_delayed(self, arg: tuple[RadioNode, int, bytes, int, bool]) -> None:
        src, cycles, frame, tx_ts, rx_after = arg
        if src.power_cycles != cycles:  # switched off while waiting: the frame never left
            return
        self.transmit(src, frame, self.loop.now, rx_after, tx_ts)

    def transmit(self, src: RadioNode, frame: bytes, t_start: float, rx_after: bool, tx_ts: int | None = None) -> None:
        on_air = fcs_append(frame)
        duration = self._air_time.get(len(on_air))
        if duration is None:
            duration = self._air_time[len(on_air)] = self.model.phy.air_time_s(len(on_air))
        t_rmarker = t_start + self._rmarker_s
        src.state.tx_ts = (src.clock.ticks(t_rmarker) + src.programmed_delay) % WRAP if tx_ts is None else tx_ts
        t_end = t_start + duration
        self.frames_on_air += 1
        if self.airtime is not None:
            self.airtime.add(t_start, t_end, self.loop.now)
        loop = self.loop

        air = _OnAir(src, on_air, t_start, t_end)
        if self._on_air:
            live = [o for o in self._on_air if o.t_end > t_start]
            for other in live:
                if not other.collided:
                    self.collisions += 1
                other.collided = air.collided = True
            live.append(air)
            self._on_air = live
        else:
            self._on_air = [air]

        receptions: list[tuple[RadioNode, _Incoming]] = []
        if len(frame) >= 7:
            pan = frame[3] | frame[4] << 8
            dst = frame[5] | frame[6] << 8
            # The hardware frame filter: only frames for a node wake its microcontroller, so
            # only they need a timestamp and an event.
            targets = self.nodes if dst == ADDR_BROADCAST else self._by_address.get(dst, ())
            overhearing = [n for n in self._listeners if n.hears_all and n.address != dst]
            if overhearing and dst != ADDR_BROADCAST:
                targets = [*targets, *overhearing]
            p_src = src.position(t_start)
            channel = self.channel
            outliers = self.model.outlier_prob > 0
            per_distance = self._per_distance
            s0, k, nlos2, scale = self._noise
            for node in targets:
                if node is src or not node.powered or node.pan_id != pan:
                    continue
                p_dst = node.position(t_start)
                geo = math.dist(p_dst, p_src)
                d = geo + self.link_bias_m(src.address, node.address) if outliers else geo
                if self._steps:
                    d += self.step_bias_m(src.address, node.address, t_start)
                if channel is not None:
                    extra, blocked = channel.excess(src, p_src, node, p_dst, t_start)
                    d += extra
                    kd = k * geo
                    jitter = self.jitter() * math.sqrt(s0 + kd * kd + (nlos2 if blocked else 0.0)) * scale
                elif per_distance:
                    kd = k * geo
                    jitter = self.jitter() * math.sqrt(s0 + kd * kd) * scale
                else:
                    jitter = self.jitter() * self.rx_jitter_ticks
                t_air = d / SPEED_OF_LIGHT_MPS
                rx_digital = t_rmarker + src.tx_delay_s + t_air + node.rx_delay_s
                receptions.append((node, _Incoming(air, t_start + t_air, float(node.clock.ticks(rx_digital)), jitter)))
        # One event ends the frame for the sender and then for its receivers: they hear its
        # end one time of flight (tens of ns) later, far below the engines' microsecond clock;
        # their timestamps keep the exact time of flight.
        loop.at(t_end, self._frame_over, (src, rx_after, receptions))

    def _frame_over(self, arg: tuple[RadioNode, bool, list[tuple[RadioNode, _Incoming]]]) -> None:
        src, rx_after, receptions = arg
        src._tx_done(rx_after)
        for node, rx in receptions:
            node._frame_end(rx)
