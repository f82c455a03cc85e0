"""A minimal in-test air for the C engines: ideal propagation, fixed air time, optional frame
drops, collisions (two frames overlapping in time reach nobody) and microcontroller clocks that
run fast or slow by their own ppm. The full physical model is uwbloc.sim; this one is small
enough to reason about exactly."""
from __future__ import annotations

import heapq
import itertools
from collections.abc import Callable
from fractions import Fraction

from uwbloc.core.engines import RadioEvent

from .exchange import C_AIR, Clock

AIR_TIME_S = Fraction(200, 10**6)


RADIO_ERR = -10  # UWBLOC_ERR_RADIO


class FakeRadio:
    """A RadioPort whose received frame and timestamps are plain attributes; it keeps what was
    sent, how often the receiver was started and the order of the receiver ops. `fail[op] = n`
    makes the next n calls of that op fail as a glitching SPI bus would (the state is left as
    it was). Subclasses decide where frames go."""

    def __init__(self) -> None:
        self.rx_on = False
        self.rx_buf: bytes | None = None
        self.tx_ts = self.rx_ts = 0
        self.sent: list[bytes] = []
        self.rx_starts = 0
        self.ops: list[str] = []
        self.fail: dict[str, int] = {}

    def _fails(self, op: str) -> bool:
        self.ops.append(op)
        if self.fail.get(op, 0) > 0:
            self.fail[op] -= 1
            self.ops[-1] += " failed"
            return True
        return False

    def tx_start(self, frame: bytes, flags: int) -> int:
        if self._fails("tx_start"):
            return RADIO_ERR
        self.rx_on = False
        self.sent.append(frame)
        return 0

    def rx_start(self) -> int:
        if self._fails("rx_start"):
            return RADIO_ERR
        self.rx_on = True
        self.rx_starts += 1
        return 0

    def trx_off(self) -> int:
        if self._fails("trx_off"):
            return RADIO_ERR
        self.rx_on = False
        return 0

    def rx_frame(self) -> bytes | None:
        return self.rx_buf

    def tx_timestamp(self) -> int | None:
        return None if self._fails("tx_timestamp") else self.tx_ts

    def rx_timestamp(self) -> int | None:
        return None if self._fails("rx_timestamp") else self.rx_ts


class Port(FakeRadio):
    """One node's radio on the air, and the engine it drives. Its microcontroller's clock (the
    engine's `now`) runs `mcu_ppm` fast."""

    def __init__(self, air: Air, position_m: float, clock: Clock, mcu_ppm: float = 0.0) -> None:
        super().__init__()
        self.air, self.position_m, self.clock = air, position_m, clock
        self._rate = 1 + Fraction(mcu_ppm) / 1_000_000
        self.engine: object = None
        self._generation = 0

    def now_us(self) -> int:
        return int(self.air.now * 10**6 * self._rate)

    def tx_start(self, frame: bytes, flags: int) -> int:
        err = super().tx_start(frame, flags)
        if err == 0:
            self.air.transmit(self, frame, bool(flags & 1))
        return err

    # engine plumbing
    def deliver(self, event: RadioEvent) -> None:
        deadline = self.engine.on_event(int(event), self.now_us())  # type: ignore[attr-defined]
        self._generation += 1
        if deadline != 0xFFFFFFFFFFFFFFFF:
            gen = self._generation
            self.air.at(Fraction(deadline, 10**6) / self._rate, lambda: self._timeout(gen))

    def _timeout(self, gen: int) -> None:
        if gen == self._generation:
            self.deliver(RadioEvent.TIMEOUT)


class Transmission:
    def __init__(self, src: Port, frame: bytes, start: Fraction) -> None:
        self.src, self.frame, self.start, self.end = src, frame, start, start + AIR_TIME_S
        self.collided = False


class Air:
    def __init__(self) -> None:
        self.now = Fraction(0)
        self.ports: list[Port] = []
        self._queue: list[tuple[Fraction, int, Callable[[], None]]] = []
        self._seq = itertools.count()
        self.drop: Callable[[bytes, Port], bool] = lambda frame, port: False
        self.log: list[Transmission] = []   # every transmission, in order
        self.collisions = 0                 # frames overlapping one another on the air
        self._live: list[Transmission] = []

    def port(self, position_m: float, clock: Clock = Clock(), mcu_ppm: float | None = None) -> Port:
        """A node; its microcontroller's clock runs as fast as its radio's unless told otherwise."""
        p = Port(self, position_m, clock, clock.drift_ppm if mcu_ppm is None else mcu_ppm)
        self.ports.append(p)
        return p

    def now_us(self) -> int:
        return int(self.now * 10**6)

    def at(self, t: Fraction, fn: Callable[[], None]) -> None:
        heapq.heappush(self._queue, (t, next(self._seq), fn))

    def transmit(self, src: Port, frame: bytes, rx_after: bool) -> None:
        src.tx_ts = src.clock.stamp(self.now)
        tx = Transmission(src, frame, self.now)
        self._live = [o for o in self._live if o.end > self.now]
        for other in self._live:  # the air is one room: overlapping frames destroy each other
            if not other.collided:
                self.collisions += 1
            other.collided = tx.collided = True
        self._live.append(tx)
        self.log.append(tx)

        def sent() -> None:
            src.rx_on = rx_after
            src.deliver(RadioEvent.PACKET_SENT)
        self.at(self.now + AIR_TIME_S, sent)
        for dst in self.ports:
            if dst is src:
                continue
            tof = Fraction(abs(dst.position_m - src.position_m)) / C_AIR
            self.at(self.now + tof + AIR_TIME_S, lambda dst=dst, tof=tof: self._arrive(dst, tx, tof))

    def _arrive(self, dst: Port, tx: Transmission, tof: Fraction) -> None:
        frame = tx.frame
        if not dst.rx_on or tx.collided or self.drop(frame, dst):
            return
        dst.rx_on = False
        dst.rx_buf = frame
        dst.rx_ts = dst.clock.stamp(self.now - AIR_TIME_S)  # RMARKER: start of the frame
        dst.deliver(RadioEvent.PACKET_RECEIVED)

    def run_until(self, t_s: float) -> None:
        end = Fraction(t_s)
        while self._queue and self._queue[0][0] <= end:
            self.now, _, fn = heapq.heappop(self._queue)
            fn()
        self.now = end
