"""A room of TDoA anchors and listening tags on the scripted air, with the host's view of each
tag's table (polled over the app channel every 15 ms, as the host does) scored against the
true distance differences."""
from __future__ import annotations

import math
import random
from dataclasses import dataclass, field

from uwbloc.core.tdoa_engines import (
    TdoaAnchorEngine,
    TdoaAnchorSettings,
    TdoaTagEngine,
    TdoaTagSettings,
)
from uwbloc.protocol import TDOA_PER_PAGE, AppPoll, AppTdoa, PollKind, decode_app

from .tdoa_air import WRAP, Clock, Node, Position, TdoaAir

PAN = 0xDECA
# A 6 x 6 x 3 m room, anchors alternately near the floor and the ceiling.
ROOM = ((0.0, 0.0, 0.2), (6.0, 0.0, 2.8), (6.0, 6.0, 0.2), (0.0, 6.0, 2.8),
        (0.0, 0.0, 2.8), (6.0, 0.0, 0.2), (6.0, 6.0, 2.8), (0.0, 6.0, 0.2))


@dataclass
class Sample:
    t: float
    a: int
    b: int
    tdoa_m: float
    count: int
    truth_m: float

    @property
    def error_m(self) -> float:
        return self.tdoa_m - self.truth_m


@dataclass
class Tag:
    node: Node
    engine: TdoaTagEngine
    position: Position
    samples: list[Sample] = field(default_factory=list)


class Room:
    def __init__(self, anchors: tuple[tuple[float, float, float], ...] = ROOM, slot_us: int = 500, ppm: float = 20.0,
                 seed: int = 1, start_spread_s: float = 0.01, slot_count: int | None = None, **air_kw: float) -> None:
        self.rng = random.Random(seed)
        self.air = TdoaAir(**air_kw)
        self.positions = {i + 1: p for i, p in enumerate(anchors)}
        self.slot_us, self.slot_count = slot_us, slot_count or len(anchors)
        self.ppb = round(ppm * 1000)
        self.anchors: dict[int, Node] = {}
        for aid, p in self.positions.items():
            n = self.air.node(f"anchor {aid}", p, self.random_clock())
            n.engine = TdoaAnchorEngine(n, self.anchor_settings(aid))
            self.anchors[aid] = n
            self.air.start(n, self.rng.random() * start_spread_s)
        self.tags: list[Tag] = []
        self.score_after_s = 0.5
        self._poll0 = AppPoll(what=PollKind.TDOA, page=0).encode()

    def random_clock(self) -> Clock:
        return Clock(self.rng.randrange(WRAP), self.rng.randint(-self.ppb, self.ppb))

    def anchor_settings(self, aid: int) -> TdoaAnchorSettings:
        return TdoaAnchorSettings(pan_id=PAN, address=aid, anchor_id=aid, slot=aid - 1,
                                  slot_count=self.slot_count, slot_us=self.slot_us)

    def tag(self, position: tuple[float, float, float] | Position, clock: Clock | None = None) -> Tag:
        pos = position if callable(position) else (lambda t, p=tuple(position): p)
        n = self.air.node(f"tag {len(self.tags)}", pos, clock or self.random_clock())
        n.engine = TdoaTagEngine(n, TdoaTagSettings(pan_id=PAN))
        self.air.start(n)
        tag = Tag(n, n.engine, pos)
        self.tags.append(tag)
        return tag

    def reboot(self, aid: int) -> None:
        n = self.anchors[aid]
        n.reboot(self.random_clock(), TdoaAnchorEngine(n, self.anchor_settings(aid)))

    def switch_off(self, aid: int) -> None:
        n = self.anchors[aid]
        n.powered = False
        n.state.rx_enabled = 0

    # --- the host's polls
    def pages(self, tag: Tag) -> list[AppTdoa]:
        now_us = self.air.now // 10**6
        first = decode_app(tag.engine.handle_app(self._poll0, now_us))
        assert isinstance(first, AppTdoa)
        out = [first]
        for page in range(1, math.ceil(first.fresh_total / TDOA_PER_PAGE)):
            reply = decode_app(tag.engine.handle_app(AppPoll(what=PollKind.TDOA, page=page).encode(), now_us))
            assert isinstance(reply, AppTdoa) and reply.latch == first.latch
            out.append(reply)
        return out

    def poll(self) -> None:
        t = self.air.now / 1e12
        for tag in self.tags:
            pages = self.pages(tag)
            entries = [e for p in pages for e in p.entries][:pages[0].fresh_total]
            for e in entries:
                t_meas = t - (e.age_ms + 0.5) / 1000  # ages are whole milliseconds, truncated
                p = tag.position(t_meas)
                truth = math.dist(p, self.positions[e.anchor_b]) - math.dist(p, self.positions[e.anchor_a])
                if t >= self.score_after_s:
                    tag.samples.append(Sample(t, e.anchor_a, e.anchor_b, e.tdoa_mm / 1000, e.count, truth))

    def run(self, t_s: float, poll_period_s: float = 0.015) -> None:
        self.air.run_until(t_s, every=self.poll, period_s=poll_period_s)

    def sent(self) -> int:
        return sum(n.engine.counters["sent"] for n in self.anchors.values())  # type: ignore[attr-defined]
