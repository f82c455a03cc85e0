"""Polling the onboard distance table and attitude over the app channel (seed 4.1.1).

Every period (15 ms by default) the poller asks for each page of distances, then for the
attitude: the link carries one 30-byte packet each way, so they cannot come together. The
schedule is drift-free: tick k is due at t0 + k * period on the transport's monotonic clock,
and a tick that is more than a period late is skipped (counted), not squeezed in.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from uwbloc.bounded import Decimated
from uwbloc.link.transport import LinkError, Transport
from uwbloc.protocol import (DISTANCES_PER_PAGE, STATS_PER_PAGE, AppAttitude, AppConfig, AppDistances, AppPoll,
                             AppStats, AppType, PollKind, ProtocolError, TagMode, decode_app)

from .deck_config import ask, configure_deck

_DIST = int(AppType.DISTANCES)
_ATT = int(AppType.ATTITUDE)
_ERR = int(AppType.ERROR)
_PAGE_OFFSET = AppDistances.OFFSETS["page"]


def _is_page(page: int) -> Callable[[bytes], bool]:
    """Accepts the app_distances reply for `page` (late replies to other pages are not it)."""
    return lambda b: len(b) > _PAGE_OFFSET and b[0] == _DIST and b[_PAGE_OFFSET] == page


# Age readings arrive in whole milliseconds (truncated): on average half a millisecond more.
_AGE_ROUNDING_S = 0.0005


def reading_instants(t_reply_s: np.ndarray | float, ages_s: np.ndarray, rtt_s: np.ndarray | float) -> np.ndarray:
    """When the deck took each reading on the host's clock: its reply's arrival minus its age,
    the rounding of the age and the downlink half of the reply's round trip."""
    return np.asarray(t_reply_s - ages_s - _AGE_ROUNDING_S - np.asarray(rtt_s) / 2, dtype=float)


@dataclass(frozen=True)
class PollSettings:
    period_s: float = 0.015
    timeout_s: float = 0.005


@dataclass
class Snapshot:
    """One poll: the distance table (all pages) and the attitude, with host timestamps."""
    t_sent: float
    t_received: float          # when the last distances page arrived
    t_reply_s: np.ndarray      # (N,) when the page holding each anchor's entry arrived
    rtt_s: np.ndarray          # (N,) the round trip of that page
    anchor_ids: np.ndarray
    distances_m: np.ndarray
    flags: np.ndarray
    ages_s: np.ndarray
    seq: int
    attitude: AppAttitude | None
    t_attitude: float | None


@dataclass
class PollStats:
    ticks: int = 0
    skipped: int = 0
    timeouts: int = 0
    bad_replies: int = 0
    lateness_s: list[float] = field(default_factory=Decimated)  # bounded: runs last hours
    t_first: float | None = None
    t_last: float | None = None

    @property
    def rate_hz(self) -> float:
        if self.t_first is None or self.t_last is None or self.t_last <= self.t_first:
            return 0.0
        return (self.ticks - 1) / (self.t_last - self.t_first)

    @property
    def jitter_ms(self) -> float:
        """Standard deviation of each tick's start against its schedule."""
        return float(np.std(self.lateness_s) * 1e3) if self.lateness_s else 0.0


class PollSchedule:
    """The cycle every poller keeps: ticks due at t0 + k * period, late ones skipped, counted."""

    def __init__(self, transport: Transport, settings: PollSettings = PollSettings()) -> None:
        self.transport = transport
        self.settings = settings
        self.clock = transport.clock
        self.stats = PollStats()
        self._t0: float | None = None
        self._k = 0

    def next_due(self) -> float:
        """When the next tick is scheduled (now, before the first): what a scheduler of several
        pollers on one clock orders them by."""
        if self._t0 is None:
            return self.clock.now()
        return self._t0 + self._k * self.settings.period_s

    def wait_next(self) -> float:
        """Sleep until the next tick is due; returns its scheduled time."""
        clock, period = self.clock, self.settings.period_s
        now = clock.now()
        if self._t0 is None:
            self._t0, self._k = now, 0
        due = self._t0 + self._k * period
        if now - due > period:  # fell behind: skip the slots that are gone
            missed = int((now - due) // period)
            self.stats.skipped += missed
            self._k += missed
            due = self._t0 + self._k * period
        clock.sleep_until(due)
        self._k += 1
        self.stats.lateness_s.append(clock.now() - due)
        return due

    def _start_tick(self) -> float:
        """Count a tick whose requests start now; returns the time."""
        s = self.stats
        s.ticks += 1
        t_sent = self.clock.now()
        if s.t_first is None:
            s.t_first = t_sent
        s.t_last = t_sent
        return t_sent

    def close(self) -> None:
        try:
            self.transport.close()
        except LinkError:
            pass


class Poller(PollSchedule):
    def __init__(self, transport: Transport, settings: PollSettings = PollSettings()) -> None:
        super().__init__(transport, settings)
        self.anchor_ids: tuple[int, ...] = ()
        self.onboard_threshold_mm = 0
        self.slot_count = 0   # the deck's TWR time slots, as it reported them (0: none)
        self.slot = 0
        self._pages = 1
        self._poll_att = AppPoll(what=PollKind.ATTITUDE, page=0).encode()
        # The seq of the last reply received per page: the deck keeps its readings FRESH until
        # a request names the reply that carried them (a lost reply loses no reading).
        self._seen: list[int] = [0]
        self._requests: dict[tuple[int, int], bytes] = {}

    # --- set-up
    def configure(self, anchor_ids: tuple[int, ...] | None = None, threshold_mm: int | None = None,
                  rho_permille: int | None = None, slot_count: int | None = None,
                  slot: int | None = None) -> AppConfig:
        """Set the deck up to range (deck_config.configure_deck, mode TWR) and take the table's
        layout from what it runs: the anchors, eq. 5.2, the time slot."""
        cfg = configure_deck(self.transport, self.settings.timeout_s * 4, TagMode.TWR, anchor_ids, threshold_mm,
                             rho_permille, slot_count, slot)
        self.anchor_ids = tuple(cfg.anchor_ids[:cfg.anchor_count])
        self.onboard_threshold_mm = cfg.threshold_mm
        self.slot_count, self.slot = cfg.slot_count, cfg.slot
        self._pages = max(1, math.ceil(len(self.anchor_ids) / DISTANCES_PER_PAGE))
        self._seen = [0] * self._pages
        return cfg

    def _distances_request(self, page: int) -> bytes:
        key = (page, self._seen[page])
        request = self._requests.get(key)
        if request is None:
            request = self._requests[key] = AppPoll(what=PollKind.DISTANCES, page=page, seen_seq=key[1]).encode()
        return request

    def stats_pages(self) -> list[AppStats]:
        """The deck's per-anchor ranging statistics (a slow poll, not part of the 15 ms cycle)."""
        out = []
        for page in range(max(1, math.ceil(len(self.anchor_ids) / STATS_PER_PAGE))):
            reply = ask(self.transport, self.settings.timeout_s * 4, AppPoll(what=PollKind.STATS, page=page).encode(),
                        int(AppType.STATS))
            if isinstance(reply, AppStats):
                out.append(reply)
        return out

    # --- the cycle
    def poll(self) -> Snapshot | None:
        """One tick's requests; None when the distances did not come (the tick still counts)."""
        transport, timeout = self.transport, self.settings.timeout_s
        clock = self.clock
        s = self.stats
        t_sent = self._start_tick()
        pages: list[AppDistances] = []
        timing: list[tuple[float, float]] = []  # per page: arrival, round trip
        for page in range(self._pages):
            t_req = clock.now()
            reply = transport.request(self._distances_request(page), timeout, accept=_is_page(page))
            if reply is None:
                s.timeouts += 1
                return None
            t_rx = clock.now()
            timing.append((t_rx, t_rx - t_req))
            try:
                pages.append(AppDistances.decode(reply))
            except ProtocolError:
                s.bad_replies += 1
                return None
        # Only a complete snapshot reaches the host: only now are its readings seen.
        self._seen = [p.seq for p in pages]
        n = len(self.anchor_ids)
        # Each entry as of its own page's reply: with more anchors than a page holds, the pages
        # are answered one round trip apart.
        table = np.array([(e.distance_mm, e.flags, e.age_ms, *timing[k]) for k, p in enumerate(pages)
                          for e in p.entries][:n], dtype=float).T
        distances, flags, ages = table[0] * 1e-3, table[1].astype(np.int64), table[2] * 1e-3
        t_reply, rtt = table[3], table[4]

        attitude, t_att = None, None
        reply = transport.request(self._poll_att, timeout, accept=lambda b: len(b) > 0 and b[0] in (_ATT, _ERR))
        if reply is None:
            s.timeouts += 1
        else:
            try:
                msg = decode_app(reply)
                if isinstance(msg, AppAttitude):
                    attitude, t_att = msg, clock.now()
            except ProtocolError:
                s.bad_replies += 1
        return Snapshot(t_sent, timing[-1][0], t_reply, rtt, np.asarray(self.anchor_ids), distances, flags, ages,
                        pages[0].seq, attitude, t_att)
