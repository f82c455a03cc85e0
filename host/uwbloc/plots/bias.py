"""Range error against elevation angle, one panel per anchor: every good reading's error
(measured - true distance) at the elevation of the tag seen from the anchor, its mean per
5-degree bin, and the range-bias model's prediction when there is one (the anchors file's in a
recording, the fitted one in `uwbloc calibrate bias --plot`). Readings the model's robust fit
counts as blocked (NLOS) are crosses; in a calibration, the held-out part is drawn hollow."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from uwbloc.calibrate.bias import Session, classify, lower_scale, pair_with_truth
from uwbloc.calibrate.errors import CalibrationError
from uwbloc.recording import RangeLog

from . import style
from .analysis import Skip, readings
from .data import RunData

_BIN_DEG = 5.0


@dataclass(frozen=True)
class ElevationPanel:
    """One anchor's readings: elevation (degrees), error (m), the model's prediction (m, or
    None), and per reading whether it is excluded (NLOS) and held out."""

    elevation_deg: np.ndarray
    error_m: np.ndarray
    predicted_m: np.ndarray | None
    excluded: np.ndarray
    held: np.ndarray


def panels_of(session: Session, predicted: np.ndarray | None, excluded: np.ndarray,
              split_s: float | None = None) -> dict[int, ElevationPanel]:
    held = session.t_s >= split_s if split_s is not None else np.zeros(session.t_s.size, dtype=bool)
    out = {}
    for a in np.unique(session.anchor_id).tolist():
        m = session.anchor_id == a
        out[int(a)] = ElevationPanel(np.degrees(session.elevation[m]), session.error_m[m],
                                     None if predicted is None else predicted[m], excluded[m], held[m])
    return out


def _session(data: RunData) -> Session:
    if data.truth is None:
        raise Skip("no ground truth to compute range errors from")
    rd = readings(data)
    t = np.concatenate([r.measured_t[r.fresh] for r in rd.by_anchor.values()])
    ids = np.concatenate([np.full(int(r.fresh.sum()), a) for a, r in rd.by_anchor.items()])
    d = np.concatenate([r.d[r.fresh] for r in rd.by_anchor.values()])
    order = np.argsort(t, kind="stable")
    log = RangeLog(t[order], ids[order], np.round(d[order] * 1000).astype(np.int64))
    try:
        return pair_with_truth(data.anchors, log, data.truth)
    except CalibrationError as e:  # no overlap: say why, as a skip
        raise Skip(str(e)) from None


def plot_bias_elevation(data: RunData) -> Figure:
    """The figure of `uwbloc plot`: a recording's readings against its truth and, if its anchors
    file carries one, the range-bias model the host applied."""
    session = _session(data)
    model = data.anchors.range_bias
    predicted = model.bias_m(session.anchor_id, session.tag) if model is not None else None
    residual = session.error_m - (predicted if predicted is not None else 0.0)
    excluded = np.zeros(session.t_s.size, dtype=bool)
    for a in np.unique(session.anchor_id):
        m = session.anchor_id == a
        r = residual[m] - (0.0 if predicted is not None else float(np.median(residual[m])))
        excluded[m] = classify(r, lower_scale(r))
    detail = (f"the host's range-bias model ({model.describe()}) in black" if model is not None
              else "no range-bias model in anchors.yaml")
    return draw_bias_elevation(data, panels_of(session, predicted, excluded), detail)


def _binned(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    if not x.size:
        return x, y
    edges = np.arange(np.floor(x.min() / _BIN_DEG) * _BIN_DEG, x.max() + _BIN_DEG, _BIN_DEG)
    k = np.digitize(x, edges) - 1
    centres, means = [], []
    for i in range(len(edges) - 1):
        m = k == i
        if m.sum() >= 5:
            centres.append(edges[i] + _BIN_DEG / 2)
            means.append(float(y[m].mean()))
    return np.asarray(centres), np.asarray(means)


def _panel(ax: Axes, data: RunData, a: int, p: ElevationPanel) -> None:
    color = style.anchor_color(data, a)
    keep = ~p.excluded
    fit, held = keep & ~p.held, keep & p.held
    ax.plot(p.elevation_deg[fit], p.error_m[fit] * 100, ".", ms=2, color=color, alpha=0.5, rasterized=True,
            label="readings" if not p.held.any() else "fit part")
    if held.any():
        ax.plot(p.elevation_deg[held], p.error_m[held] * 100, "o", ms=2.5, mfc="none", mew=0.5, color=color,
                alpha=0.6, rasterized=True, label="held out")
    ax.plot(p.elevation_deg[p.excluded], p.error_m[p.excluded] * 100, "x", ms=3, mew=0.6, color=style.BAD,
            rasterized=True, label="excluded (NLOS)")
    ax.plot(*_scaled(_binned(p.elevation_deg[keep], p.error_m[keep])), "-", lw=2.0, color=color, label="mean per 5 deg")
    e = p.error_m[keep]
    title = f"A{a}: mean {style.cm(float(e.mean()))}, std {e.std() * 100:.1f} cm" if e.size else f"A{a}: no reading"
    if p.predicted_m is not None:
        ax.plot(p.elevation_deg[keep], p.predicted_m[keep] * 100, ".", ms=1, color=style.TRUTH, alpha=0.3,
                rasterized=True)
        ax.plot(*_scaled(_binned(p.elevation_deg[keep], p.predicted_m[keep])), "--", lw=1.5, color=style.TRUTH,
                label="model (mean per 5 deg)")
        r = e - p.predicted_m[keep]
        if r.size:
            title += f"; after the model {style.cm(float(r.mean()))}, {r.std() * 100:.1f} cm"
    title += f"; {p.excluded.mean() * 100:.1f}% excluded" if p.excluded.size else ""
    if e.size:  # the excluded readings may reach metres: keep the axis on the others
        lo, hi = np.percentile(e * 100, (0.5, 99.5))
        pad = max(0.15 * (hi - lo), 2.0)
        ax.set_ylim(lo - pad, hi + pad)
    ax.axhline(0, color="gray", lw=0.8)
    ax.set_title(title, loc="left", fontsize=9)
    ax.set_ylabel("error (cm)")
    ax.grid(alpha=0.3)


def _scaled(xy: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    return xy[0], xy[1] * 100


def draw_bias_elevation(data: RunData, panels: dict[int, ElevationPanel], detail: str) -> Figure:
    ids = [a for a in data.anchors.ids if a in panels]
    if not ids:
        raise Skip("no reading paired with truth")
    rows, cols = style.grid_shape(len(ids))
    fig = style.new_figure(14, 2.6 * rows + 1.5)
    # Each anchor sees the flight over its own range of elevations: no shared axis.
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    for ax, a in zip(axes, ids):
        _panel(ax, data, a, panels[a])
    style.finish_grid(axes, len(ids), cols, "elevation of the tag seen from the anchor (deg)")
    axes[0].legend(loc="best", fontsize=7, markerscale=3, ncols=2)
    style.title(fig, data, "Range error (measured - true) against elevation", detail)
    return fig
