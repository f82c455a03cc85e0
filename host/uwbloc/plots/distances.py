"""Seed fig. 5.12-5.14: the distances per anchor with their bad readings and the share of bad
readings per anchor; the corrected (eq. 5.2) and filtered distances; measured against true
distances (truth positions interpolated at each reading's instant, and anchors.yaml)."""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from . import style
from .analysis import Skip, anchor_stats, readings, true_ranges
from .data import RunData

_TIME = "time since the start of the recording (s)"


def plot_distances(data: RunData) -> Figure:
    rd = readings(data)
    stats = anchor_stats(data, rd)
    ids = list(data.anchors.ids)
    shares = np.array([stats[a].failure_share for a in ids])
    worst = ids[int(np.argmax(shares))]
    fig = style.new_figure(14, 10)
    top, raster, bars = fig.subplots(3, 1, height_ratios=(2.2, 0.18 * len(ids) + 0.4, 1.1))
    top.sharex(raster)
    held = rd.source == "distances.csv"  # polled values: a bad reading is a held value worth showing
    for k, a in enumerate(ids):
        r, color = rd.by_anchor[a], style.anchor_color(data, a)
        good = ~r.bad
        top.plot(r.t[good] - data.t0, r.d[good], ".", ms=2, color=color, label=f"A{a}",
                 rasterized=True)  # thousands of dots: a raster layer keeps svg and pdf small
        if held:
            top.plot(r.t[r.bad] - data.t0, r.d[r.bad], "x", ms=4, mew=0.8, color=color)
        raster.plot(r.t[r.bad] - data.t0, np.full(int(r.bad.sum()), k), "|", ms=9, mew=0.8, color=color)
    what = "good readings; crosses: held values of failed rangings (REPLACED)" if held else \
        "good readings (failed rangings, logged as 0 m, are in the strip below)"
    top.set(ylabel="distance (m)", title=f"distances per anchor from {rd.source}: {what}")
    top.grid(alpha=0.3)
    top.legend(loc="upper right", ncols=min(len(ids), 8), fontsize=8, markerscale=4)
    raster.set(yticks=range(len(ids)), yticklabels=[f"A{a}" for a in ids], ylim=(len(ids) - 0.5, -0.5),
               xlabel="time since the start of the recording (s)", title=f"{rd.bad_label}, when they happened")
    raster.grid(alpha=0.3, axis="x")
    colors = [style.anchor_color(data, a) for a in ids]
    rects = bars.bar([f"A{a}" for a in ids], shares * 100, color=colors, edgecolor="black")
    rects[ids.index(worst)].set(hatch="//", linewidth=2.5)
    for rect, a in zip(rects, ids):
        n_bad = int(rd.by_anchor[a].bad.sum())
        bars.annotate(f"{stats[a].failure_share * 100:.1f}%\n({n_bad} of {len(rd.by_anchor[a].t)})",
                      (rect.get_x() + rect.get_width() / 2, rect.get_height()), textcoords="offset points",
                      xytext=(0, 3), ha="center", fontsize=9)
    bars.set(ylabel=f"% of {'polls' if held else 'rangings'}", xlabel="anchor",
             ylim=(0, max(float(shares.max()) * 100 * 1.4, 1.0)),
             title=f"share of {rd.bad_label} per anchor: most at A{worst} ({shares.max() * 100:.1f}%, hatched)")
    bars.grid(alpha=0.3, axis="y")
    style.title(fig, data, "Distances and bad readings (seed fig. 5.12)")
    return fig


def plot_distances_filtered(data: RunData) -> Figure:
    tab = data.filtered
    if tab is None:
        raise Skip("no filtered.csv rows (a replay of ranges records no per-poll trace)")
    ids = list(data.anchors.ids)
    rows, cols = style.grid_shape(len(ids))
    fig = style.new_figure(14, 2.2 * rows + 1.5)
    axes = np.atleast_1d(fig.subplots(rows, cols, sharex=True, squeeze=False)).ravel()
    for ax, a in zip(axes, ids):
        m = tab["anchor_id"] == a
        t = tab.t[m] - data.t0
        raw, corr, filt = tab["raw_m"][m], tab["corrected_m"][m], tab["filtered_m"][m]
        changed = np.isfinite(raw) & np.isfinite(corr) & (np.abs(corr - raw) > 1e-6)
        ax.plot(t, raw, ".", ms=2, color="0.6", label="raw (as polled)", rasterized=True)
        ax.plot(t, corr, lw=0.8, color=style.anchor_color(data, a), label="corrected (eq. 5.2)")
        ax.plot(t[changed], corr[changed], "o", ms=3, mfc="none", color=style.BAD, label="limited by eq. 5.2")
        ax.plot(t, filt, lw=1.3, color=style.TRUTH, label="filtered / predicted")
        ax.set_title(f"A{a}: {int(changed.sum())} of {int(np.isfinite(raw).sum())} readings limited by eq. 5.2",
                     loc="left", fontsize=9)
        ax.set_ylabel("distance (m)")
        ax.grid(alpha=0.3)
    style.finish_grid(axes, len(ids), cols, _TIME)
    axes[0].legend(loc="upper right", fontsize=8, ncols=2, markerscale=2)
    style.title(fig, data, "Corrected and filtered distances (seed fig. 5.13)",
                "filtered: the distance Kalman filter (method seed), or the range the estimate predicts (ekf, solver)")
    return fig


def plot_distances_truth(data: RunData) -> Figure:
    if data.truth is None:
        raise Skip("no ground truth to compute true distances from")
    rd = readings(data)
    stats = anchor_stats(data, rd)
    ids = list(data.anchors.ids)
    rows, cols = style.grid_shape(len(ids))
    fig = style.new_figure(14, 2.3 * rows + 1.5)
    axes = np.atleast_1d(fig.subplots(rows, cols, sharex=True, squeeze=False)).ravel()
    for ax, a in zip(axes, ids):
        r = rd.by_anchor[a]
        t = r.measured_t[r.fresh]
        true = true_ranges(data.truth, data.anchors.position(a), t)
        order = np.argsort(t)
        ax.plot(t - data.t0, r.d[r.fresh], ".", ms=2, color=style.anchor_color(data, a), label="measured",
                rasterized=True)
        ax.plot(t[order] - data.t0, true[order], color=style.TRUTH, lw=1.0, label="true", zorder=3)
        s = stats[a]
        ax.set_title(f"A{a}: bias {style.cm(s.bias_m)}, std {abs(s.std_m) * 100:.1f} cm, "
                     f"{s.outlier_share * 100:.1f}% beyond 30 cm", loc="left", fontsize=9)
        ax.set_ylabel("distance (m)")
        ax.grid(alpha=0.3)
    style.finish_grid(axes, len(ids), cols, _TIME)
    axes[0].legend(loc="upper right", fontsize=8, markerscale=3)
    style.title(fig, data, "Measured against true distances (seed fig. 5.14)",
                f"good readings from {rd.source}; true distance from the interpolated truth and anchors.yaml")
    return fig
