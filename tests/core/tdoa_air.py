"""A scripted air for the TDoA engines: nodes in 3D with free-running 40-bit clocks, delayed
and immediate transmissions, frame air times of the DW1000 PHY, half duplex, collisions, and
the tests' own frame drops, reboots and timestamp noise. Time is integer picoseconds, so every
timestamp is exact (a counter truncated to its tick), also past the 40-bit wrap.

The nodes' radios are the simulator's C ops (`struct sim_radio`), so a C engine reads its
frames and timestamps without calling back into Python: a minute of eight anchors takes
seconds."""
from __future__ import annotations

import heapq
import itertools
import math
import random
from collections.abc import Callable
from dataclasses import dataclass

from uwbloc.core import ffi
from uwbloc.core.engines import NEVER, RX_AFTER, CRadio, RadioEvent
from uwbloc.protocol.fcs import FCS_SIZE
from uwbloc.sim.phy import PhyMode

TICK_HZ = 63_897_600_000
WRAP = 1 << 40
C_AIR = 299_702_547
PS = 10**12
_K = 10**21  # ps (1e12) times ppb (1e9)

Position = Callable[[float], tuple[float, float, float]]


@dataclass(frozen=True)
class Clock:
    """A DW1000 counter: offset, rate error in parts per billion."""
    offset_ticks: int = 0
    drift_ppb: int = 0

    def ticks(self, t_ps: int) -> int:
        """Unwrapped counter at true time t_ps (truncated to a tick)."""
        return self.offset_ticks + t_ps * TICK_HZ * (10**9 + self.drift_ppb) // _K

    def stamp(self, t_ps: int) -> int:
        return self.ticks(t_ps) % WRAP

    def time_of(self, ticks40: int, near_ps: int) -> int:
        """First picosecond at which the counter shows ticks40, the occurrence after near_ps."""
        unwrapped = self.ticks(near_ps) + (ticks40 - self.stamp(near_ps)) % WRAP
        k = TICK_HZ * (10**9 + self.drift_ppb)
        return -((-(unwrapped - self.offset_ticks) * _K) // k)


class Node(CRadio):
    def __init__(self, air: TdoaAir, name: str, position: Position, clock: Clock) -> None:
        super().__init__()
        self.air, self.name, self.position, self.clock = air, name, position, clock
        self.engine: object = None
        self.powered = True
        self.rx_since = 0
        self.busy_until = 0
        self._gen = 0
        self.state.tx_min_lead = air.rmarker_ticks + 64
        self.received = 0

    def deliver(self, event: RadioEvent) -> None:
        if not self.powered or self.engine is None:
            return
        air, st = self.air, self.state
        now = air.now
        st.now_ts = self.clock.stamp(now + air.latency_ps)
        was_on = st.rx_enabled
        deadline = self.engine.on_event(int(event), now // 10**6)  # type: ignore[attr-defined]
        if st.tx_pending:
            st.tx_pending = 0
            frame = ffi.buffer(st.tx_buf, st.tx_len)[:]
            # Timestamps refer to the RMARKER at the antenna: a delayed frame's digital RMARKER
            # is at tx_at, and it leaves the antenna the TX antenna delay later, as reported.
            if st.tx_delayed:
                st.tx_ts = (int(st.tx_at) + air.tx_delay_ticks) % WRAP
                t_rm = self.clock.time_of(int(st.tx_ts), now)
            else:
                t_rm = now + air.latency_ps + air.rmarker_ps
                st.tx_ts = self.clock.stamp(t_rm)
            air.transmit(self, frame, t_rm - air.rmarker_ps, bool(st.tx_flags & RX_AFTER))
        elif st.rx_enabled and not was_on:
            self.rx_since = now
        self._gen += 1
        if deadline != NEVER:
            gen = self._gen
            air.at(max(deadline * 10**6, now), lambda: self._timer(gen))

    def _timer(self, gen: int) -> None:
        if gen == self._gen:
            self.deliver(RadioEvent.TIMEOUT)

    def reboot(self, clock: Clock, engine: object) -> None:
        """Power cycle: a new clock (the DW1000 counter restarts) and a fresh engine."""
        self.clock = clock
        self.engine = engine
        st = self.state
        st.rx_enabled = st.tx_pending = st.busy = 0
        self._gen += 1
        self.deliver(RadioEvent.INIT)


class TdoaAir:
    def __init__(self, phy: PhyMode = PhyMode(), latency_us: float = 100.0, noise_ticks: float = 0.0,
                 seed: int = 1) -> None:
        self.now = 0
        self.phy = phy
        self.rmarker_ps = round(phy.rmarker_s * PS)
        self.rmarker_ticks = round(phy.rmarker_s * TICK_HZ)
        self.latency_ps = round(latency_us * 1e6)
        self.tx_delay_ticks = 16436  # the radio's TX antenna delay: reported stamps include it
        self.noise_ticks = noise_ticks
        self.rng = random.Random(seed)
        self.nodes: list[Node] = []
        self._queue: list[tuple[int, int, Callable[[], None]]] = []
        self._seq = itertools.count()
        self._on_air: list[list] = []  # [start, end, collided]
        self.drop: Callable[[bytes, Node, Node], bool] = lambda frame, src, dst: False
        self.frames = 0
        self.collisions = 0
        self.on_frame: Callable[[Node, bytes, int], None] | None = None  # observer: (src, frame, t_rmarker)

    def node(self, name: str, position: tuple[float, float, float] | Position, clock: Clock = Clock()) -> Node:
        pos = position if callable(position) else (lambda t, p=tuple(position): p)
        n = Node(self, name, pos, clock)
        self.nodes.append(n)
        return n

    def at(self, t_ps: int, fn: Callable[[], None]) -> None:
        heapq.heappush(self._queue, (t_ps, next(self._seq), fn))

    def start(self, node: Node, t_s: float = 0.0) -> None:
        self.at(round(t_s * PS), lambda: node.deliver(RadioEvent.INIT))

    def transmit(self, src: Node, frame: bytes, t_start: int, rx_after: bool) -> None:
        duration = round(self.phy.air_time_s(len(frame) + FCS_SIZE) * PS)
        t_end = t_start + duration
        t_rm = t_start + self.rmarker_ps
        self.frames += 1
        src.state.busy = 1
        src.state.rx_enabled = 0
        entry = [t_start, t_end, False]
        live = [o for o in self._on_air if o[1] > t_start]
        for other in live:
            if other[0] < t_end:
                if not other[2]:
                    self.collisions += 1
                other[2] = entry[2] = True
        live.append(entry)
        self._on_air = live
        if self.on_frame is not None:
            self.on_frame(src, frame, t_rm)
        p_src = src.position(t_start / PS)
        for dst in self.nodes:
            if dst is src:
                continue
            tof = round(math.dist(p_src, dst.position(t_start / PS)) / C_AIR * PS)
            self.at(t_end + tof,
                    lambda dst=dst, tof=tof: self._arrive(src, dst, frame, entry, t_start + tof, t_rm + tof))

        def sent() -> None:
            src.state.busy = 0
            if not src.powered:
                return
            if rx_after:
                src.state.rx_enabled = 1
                src.rx_since = self.now
            src.deliver(RadioEvent.PACKET_SENT)
        self.at(t_end, sent)

    def _arrive(self, src: Node, dst: Node, frame: bytes, entry: list, t_preamble: int, t_rm: int) -> None:
        st = dst.state
        if not dst.powered or not st.rx_enabled or dst.rx_since > t_preamble or entry[2] or self.drop(frame, src, dst):
            return
        st.rx_enabled = 0
        stamp = dst.clock.ticks(t_rm)
        if self.noise_ticks:
            stamp += round(self.rng.gauss(0.0, self.noise_ticks))
        st.rx_ts = stamp % WRAP
        ffi.memmove(st.rx_buf, frame, len(frame))
        st.rx_len = len(frame)
        st.rx_valid = 1
        dst.received += 1
        dst.deliver(RadioEvent.PACKET_RECEIVED)

    def run_until(self, t_s: float, every: Callable[[], None] | None = None, period_s: float = 0.015) -> None:
        """Run to t_s; with `every`, call it each period_s of air time (a host poll)."""
        end = round(t_s * PS)
        step = round(period_s * PS)
        next_call = (self.now // step + 1) * step if every is not None else None
        queue = self._queue
        while queue and queue[0][0] <= end:
            t = queue[0][0]
            if next_call is not None and next_call <= t:
                self.now = next_call
                every()  # type: ignore[misc]
                next_call += step
                continue
            self.now, _, fn = heapq.heappop(queue)
            fn()
        self.now = end
