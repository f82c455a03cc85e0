"""Polling the tag's TDoA table over the app channel (docs/tdoa.md).

Every period the poller asks for page 0, which latches the table on the Crazyflie, then for
the further pages of that latch when more than four pairs are fresh. Eight anchors in a ring
give eight fresh pairs: two requests per poll, as many as the distances of eight anchors. The
schedule (and its statistics) is the range poller's. `configure` puts the deck in TDoA mode.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from uwbloc.protocol import TDOA_PER_PAGE, AppConfig, AppPoll, AppTdoa, AppType, PollKind, ProtocolError, TagMode

from .deck_config import configure_deck
from .poller import PollSchedule

_TDOA = int(AppType.TDOA)
_PAGE_OFFSET = AppTdoa.OFFSETS["page"]


def _is_page(page: int) -> Callable[[bytes], bool]:
    """Accepts the app_tdoa reply for `page` (late replies to other pages are not it)."""
    return lambda b: len(b) > _PAGE_OFFSET and b[0] == _TDOA and b[_PAGE_OFFSET] == page


@dataclass(frozen=True)
class TdoaSnapshot:
    """One poll: the fresh pairs of one latch, with host timestamps."""
    t_sent: float
    t_received: float      # when the last page arrived
    t_reply_s: np.ndarray  # (N,) when the page holding each pair arrived
    rtt_s: np.ndarray      # (N,) the round trip of that page
    latch: int
    anchor_a: np.ndarray
    anchor_b: np.ndarray
    tdoa_m: np.ndarray
    count: np.ndarray
    ages_s: np.ndarray


class TdoaPoller(PollSchedule):
    """The range poller's schedule with the TDoA table's pages."""

    def configure(self, anchor_ids: tuple[int, ...] | None = None) -> AppConfig:
        """Switch the deck to listening (mode TDOA). The listener needs no list of anchors; the
        one sent (None: the deck's own) and the deck's TWR settings stay for ranging later."""
        return configure_deck(self.transport, self.settings.timeout_s * 4, TagMode.TDOA, anchor_ids)

    def _page(self, page: int) -> tuple[AppTdoa, float, float] | None:
        clock, s = self.clock, self.stats
        t_req = clock.now()
        reply = self.transport.request(AppPoll(what=PollKind.TDOA, page=page).encode(), self.settings.timeout_s,
                                       accept=_is_page(page))
        if reply is None:
            s.timeouts += 1
            return None
        t_rx = clock.now()
        try:
            return AppTdoa.decode(reply), t_rx, t_rx - t_req
        except ProtocolError:
            s.bad_replies += 1
            return None

    def poll(self) -> TdoaSnapshot | None:
        """One tick's requests; None when a page did not come (the tick still counts)."""
        t_sent = self._start_tick()
        first = self._page(0)
        if first is None:
            return None
        got = [first]
        for page in range(1, math.ceil(first[0].fresh_total / TDOA_PER_PAGE)):
            more = self._page(page)
            if more is None:
                return None
            if more[0].latch != first[0].latch:  # another host latched in between
                self.stats.bad_replies += 1
                return None
            got.append(more)
        # Each pair as of its own page's reply (the pages are answered one round trip apart).
        rows = [(e.anchor_a, e.anchor_b, e.tdoa_mm, e.count, e.age_ms, t_rx, rtt)
                for p, t_rx, rtt in got for e in p.entries][:first[0].fresh_total]
        cols = np.array(rows, dtype=float).reshape(-1, 7).T
        return TdoaSnapshot(t_sent, got[-1][1], cols[5], cols[6], first[0].latch, cols[0].astype(int),
                            cols[1].astype(int), cols[2] * 1e-3, cols[3].astype(int), cols[4] * 1e-3)
