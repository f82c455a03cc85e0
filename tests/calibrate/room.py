"""A small room for the self-localization engines: a base station and anchors on the ideal air
of tests/core (exact timestamps, frames dropped on demand), the base's serial messages decoded."""
from __future__ import annotations

from dataclasses import dataclass, field

from uwbloc.core.engines import AnchorEngine, AnchorSettings, BaseBridge, LocalizeSettings, RadioEvent
from uwbloc.protocol import (ADDR_BASE_STATION, MAX_ANCHORS, MESSAGES, PAN_ID, LocalizeEnd, SerialAnchorRange,
                             SerialLocalizeDone, SerialStartLocalize)

from ..core.air import Air, Port
from ..core.exchange import Clock


@dataclass
class Room:
    air: Air
    base: Port
    anchors: dict[int, Port]
    serial: list[object] = field(default_factory=list)

    @property
    def bridge(self) -> BaseBridge:
        return self.base.engine  # type: ignore[return-value]

    def start(self, session: int = 7, rangings: int = 3, ids: tuple[int, ...] | None = None,
              pair_timeout_ms: int = 20, now_s: float = 0.0) -> int:
        if ids is None:
            ids = tuple(sorted(self.anchors))
        msg = start_message(session, rangings, ids, pair_timeout_ms)
        rc = self.bridge.start(msg, round(now_s * 1e6))
        if rc == 0:
            self.base.deliver(RadioEvent.TIMEOUT)  # arm the bridge's deadline, as the platform does
        return rc

    def readings(self) -> list[SerialAnchorRange]:
        return [m for m in self.serial if isinstance(m, SerialAnchorRange)]

    def done(self) -> list[SerialLocalizeDone]:
        return [m for m in self.serial if isinstance(m, SerialLocalizeDone)]

    def turns(self) -> list[SerialLocalizeDone]:
        return [m for m in self.done() if m.end == LocalizeEnd.TURN]

    def final(self) -> SerialLocalizeDone | None:
        finals = [m for m in self.done() if m.end != LocalizeEnd.TURN]
        assert len(finals) <= 1, finals
        return finals[0] if finals else None

    def run_until_final(self, limit_s: float = 5.0, step_s: float = 0.01) -> float:
        """Run until the final report; returns the simulated time it came at."""
        t = self.air.now
        while self.final() is None and t < limit_s:
            t = float(t + step_s)
            self.air.run_until(t)
        assert self.final() is not None, f"no final report within {limit_s} s"
        return t


def start_message(session: int, rangings: int, ids: tuple[int, ...], pair_timeout_ms: int) -> bytes:
    """A serial_start_localize for these anchors (ids in the order given: the bridge checks it)."""
    return SerialStartLocalize(session=session, rangings=rangings, anchor_count=len(ids),
                               anchor_ids=tuple(ids) + (0,) * (MAX_ANCHORS - len(ids)),
                               pair_timeout_ms=pair_timeout_ms).encode()


def build_room(positions: dict[int, float], localize: LocalizeSettings = LocalizeSettings(),
               base_x: float = 1.0) -> Room:
    air = Air()
    serial: list[object] = []
    base = air.port(base_x, Clock(offset_ticks=123_456_789, drift_ppm=-4.0))

    def sink(msg: bytes) -> int:
        serial.append(MESSAGES["serial"][msg[0]].decode(msg))
        return 0

    base.engine = BaseBridge(base, localize, sink, PAN_ID, ADDR_BASE_STATION)
    base.deliver(RadioEvent.INIT)
    anchors = {}
    for i, (aid, x) in enumerate(sorted(positions.items())):
        p = air.port(x, Clock(offset_ticks=1_000_003 * (i + 1) ** 3, drift_ppm=(-1) ** i * 10.0))
        p.engine = AnchorEngine(p, AnchorSettings(PAN_ID, aid, localize=localize))  # at anchor_address(aid)
        p.deliver(RadioEvent.INIT)
        anchors[aid] = p
    return Room(air, base, anchors, serial)


def switch_off(room: Room, anchor_id: int) -> None:
    """The anchor neither hears nor sends (the air forgets its port)."""
    room.air.ports = [p for p in room.air.ports if p is not room.anchors[anchor_id]]
