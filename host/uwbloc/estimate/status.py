"""Status analysis (seed 4.1.2): judge each anchor's readings and name the one misbehaving.

`AnchorMonitor.update(batch, estimate)` returns the StatusEvents that batch caused: the onset of
a condition (dead, failing, biased, implausible) once, and a "recovered" event when it clears.
Conditions, per anchor:
  dead         no successful ranging for dead_after_s (from the readings' own times)
  failing      share of failed rangings over window_s >= failure_share (once min_attempts seen)
  biased       mean residual (measured - predicted range) over window_s beyond +-bias_m: NLOS
               (long), a moved anchor or a wrong entry in the anchors file
  implausible  a fresh reading <= 0, non-finite or beyond max_range_m
Clearing uses half the threshold (hysteresis), so a marginal anchor does not chatter.
"""
from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from .config import MonitorConfig
from .types import FRESH, REPLACED, VALID, PositionEstimate, RangeBatch

DEAD = "dead"
FAILING = "failing"
BIASED = "biased"
IMPLAUSIBLE = "implausible"
RECOVERED = "recovered"


@dataclass(frozen=True)
class StatusEvent:
    t: float
    anchor_id: int
    kind: str  # dead | failing | biased | implausible | recovered
    message: str  # one line naming the anchor, e.g. "anchor 3: no successful ranging for 0.8 s (...)"
    condition: str | None = None  # for "recovered": which condition cleared


@dataclass
class _AnchorState:
    last_ok: float | None = None
    active: set[str] = field(default_factory=set)
    polls: deque[tuple[float, int, int]] = field(default_factory=deque)  # (t, successes, failures)
    residuals: deque[tuple[float, float]] = field(default_factory=deque)  # (t, residual)
    ok_n: int = 0  # running sums over the window, so a poll costs O(1)
    fail_n: int = 0
    res_sum: float = 0.0


class AnchorMonitor:
    def __init__(self, anchor_ids: Iterable[int], config: MonitorConfig | None = None) -> None:
        self.config = config or MonitorConfig()
        self.ids = tuple(int(a) for a in anchor_ids)
        self.state = {a: _AnchorState() for a in self.ids}
        self.t_start: float | None = None

    def active(self) -> dict[int, set[str]]:
        """Conditions currently in force, per anchor (empty sets omitted)."""
        return {a: set(s.active) for a, s in self.state.items() if s.active}

    def update(self, batch: RangeBatch, estimate: PositionEstimate | None = None) -> list[StatusEvent]:
        cfg = self.config
        t = float(batch.t)
        if self.t_start is None:
            self.t_start = t
        events: list[StatusEvent] = []
        flags = np.asarray(batch.flags).tolist()
        dist = np.asarray(batch.distances_m, dtype=float).tolist()
        mts = np.asarray(batch.measured_t, dtype=float).tolist()
        res = None
        if estimate is not None and len(estimate.residuals_m) == len(flags):
            res = np.asarray(estimate.residuals_m, dtype=float).tolist()
        horizon = t - cfg.window_s
        for j, a in enumerate(np.asarray(batch.anchor_ids).tolist()):
            st = self.state.get(a)
            if st is None:  # an anchor the monitor was not told about: track it anyway
                st = self.state[a] = _AnchorState()
            f, d = flags[j], dist[j]
            fresh = bool(f & FRESH) and bool(f & VALID)
            # implausible values
            if fresh and not (0.0 < d < cfg.max_range_m and math.isfinite(d)):
                if IMPLAUSIBLE not in st.active:
                    st.active.add(IMPLAUSIBLE)
                    events.append(StatusEvent(t, a, IMPLAUSIBLE,
                                              f"anchor {a}: implausible reading {d:g} m (expected "
                                              f"0-{cfg.max_range_m:g} m)"))
                fresh = False  # not a successful ranging
            elif fresh and IMPLAUSIBLE in st.active:
                st.active.discard(IMPLAUSIBLE)
                events.append(StatusEvent(t, a, RECOVERED, f"anchor {a}: readings plausible again (recovered)",
                                          IMPLAUSIBLE))
            # dead / alive
            if fresh:
                if DEAD in st.active:
                    st.active.discard(DEAD)
                    silent = mts[j] - (st.last_ok if st.last_ok is not None else self.t_start)
                    events.append(StatusEvent(t, a, RECOVERED, f"anchor {a}: ranging again after {silent:.1f} s "
                                              "without (recovered)", DEAD))
                    # the window's failures were the outage, already reported: start afresh
                    st.polls.clear()
                    st.ok_n = st.fail_n = 0
                st.last_ok = mts[j]
            else:
                since = st.last_ok if st.last_ok is not None else self.t_start
                if t - since > cfg.dead_after_s and DEAD not in st.active:
                    st.active.add(DEAD)
                    what = f"for {t - since:.1f} s" if st.last_ok is not None else f"since start ({t - since:.1f} s)"
                    events.append(StatusEvent(t, a, DEAD,
                                              f"anchor {a}: no successful ranging {what} (dead or out of range)"))
            # failure share over the window
            ok, failed = (1 if fresh else 0), (1 if f & REPLACED else 0)
            st.polls.append((t, ok, failed))
            st.ok_n += ok
            st.fail_n += failed
            while st.polls[0][0] < horizon:
                _, o, fl = st.polls.popleft()
                st.ok_n -= o
                st.fail_n -= fl
            attempts = st.ok_n + st.fail_n
            share = st.fail_n / attempts if attempts else 0.0
            if FAILING not in st.active:
                if attempts >= cfg.min_attempts and share >= cfg.failure_share and DEAD not in st.active:
                    st.active.add(FAILING)
                    events.append(StatusEvent(t, a, FAILING,
                                              f"anchor {a}: {share:.0%} of rangings failed over the last "
                                              f"{cfg.window_s:g} s "
                                              "(weak link, obstruction or interference)"))
            elif share < 0.5 * cfg.failure_share and attempts >= cfg.min_attempts:
                st.active.discard(FAILING)
                events.append(StatusEvent(t, a, RECOVERED,
                                          f"anchor {a}: failure share back to {share:.0%} (recovered)", FAILING))
            # bias against the fix
            if res is not None and fresh and math.isfinite(res[j]):
                st.residuals.append((t, res[j]))
                st.res_sum += res[j]
            while st.residuals and st.residuals[0][0] < horizon:
                st.res_sum -= st.residuals.popleft()[1]
            if len(st.residuals) >= cfg.min_residuals:
                mean = st.res_sum / len(st.residuals)
                if BIASED not in st.active and abs(mean) > cfg.bias_m:
                    st.active.add(BIASED)
                    side = "longer" if mean > 0 else "shorter"
                    cause = ("NLOS, moved anchor or wrong anchors-file entry" if mean > 0
                             else "moved anchor or wrong anchors-file entry")
                    events.append(StatusEvent(t, a, BIASED,
                                              f"anchor {a}: ranges {abs(mean):.2f} m {side} than the position fix over "
                                              f"{cfg.window_s:g} s ({cause})"))
                elif BIASED in st.active and abs(mean) < 0.5 * cfg.bias_m:
                    st.active.discard(BIASED)
                    events.append(StatusEvent(t, a, RECOVERED,
                                              f"anchor {a}: ranges agree with the fix again (mean residual {mean:+.2f} "
                                              f"m, recovered)",
                                              BIASED))
        return events
