"""Seed fig. 5.4-5.7: the error vectors as a point cloud with the mean offset marked, and their
histograms per axis with mean and standard deviation. Errors are estimate - truth (metrics.py);
the first poses the metrics leave out (filter warm-up) are left out here too."""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from . import style
from .analysis import PositionErrors, position_errors
from .data import RunData


def _scored_note(pe: PositionErrors) -> str:
    return f"{len(pe.err)} poses, the first {pe.scored_from_s:.1f} s (filter warm-up) left out as in the metrics"


def plot_error_cloud(data: RunData) -> Figure:
    pe = position_errors(data)
    err, mean = pe.err, np.asarray(pe.stats.mean_error)
    fig = style.new_figure(15, 5.8)
    grid = fig.add_gridspec(1, 3, width_ratios=(1.3, 1, 1))
    ax = fig.add_subplot(grid[0], projection="3d")
    tt = pe.t - data.t0
    sc = ax.scatter(*err.T, c=tt, cmap="viridis", s=6, alpha=0.6, depthshade=False,
                    rasterized=True)  # thousands of dots: a raster layer keeps svg and pdf small
    ax.scatter(0, 0, 0, marker="+", s=200, color="black", label="zero error", depthshade=False)
    ax.scatter(*mean, marker="*", s=320, color=style.BAD, edgecolor="black", label="mean offset", depthshade=False)
    ax.plot(*np.column_stack([np.zeros(3), mean]), color=style.BAD, lw=2)
    r = float(np.percentile(np.abs(err), 99.5)) * 1.1
    ax.set(xlim=(-r, r), ylim=(-r, r), zlim=(-r, r), xlabel="error x (m)", ylabel="error y (m)",
           zlabel="error z (m)", title="error vectors")
    ax.set_box_aspect((1, 1, 1))
    ax.legend(loc="upper left", fontsize=9)
    fig.colorbar(sc, ax=ax, shrink=0.6, pad=0.12, label="time (s)")
    for k, (i, j) in enumerate(((0, 1), (0, 2))):
        a2 = fig.add_subplot(grid[k + 1])
        a2.scatter(err[:, i], err[:, j], c=tt, cmap="viridis", s=5, alpha=0.5, rasterized=True)
        a2.axhline(0, color="gray", lw=0.8)
        a2.axvline(0, color="gray", lw=0.8)
        a2.scatter(mean[i], mean[j], marker="*", s=320, color=style.BAD, edgecolor="black", zorder=5,
                   label=f"mean ({mean[i] * 100:+.1f}, {mean[j] * 100:+.1f}) cm")
        a2.set(xlim=(-r, r), ylim=(-r, r), xlabel=f"error {'xyz'[i]} (m)", ylabel=f"error {'xyz'[j]} (m)",
               title=f"{'xyz'[i]}-{'xyz'[j]} plane")
        a2.set_aspect("equal")
        a2.grid(alpha=0.3)
        a2.legend(loc="upper right", fontsize=9)
    style.title(fig, data, "Position error cloud (seed fig. 5.4-5.5)",
                f"mean offset x {style.cm(mean[0])}, y {style.cm(mean[1])}, z {style.cm(mean[2])}; "
                + _scored_note(pe))
    return fig


def plot_error_histograms(data: RunData) -> Figure:
    pe = position_errors(data)
    err = pe.err
    fig = style.new_figure(14, 4.8)
    axes = fig.subplots(1, 3, sharex=True, sharey=True)
    r = float(np.percentile(np.abs(err), 99.5)) * 1.1
    bins = np.linspace(-r, r, 41)
    stds = err.std(axis=0)
    for i, ax in enumerate(axes):
        e = err[:, i]
        mean, std = float(e.mean()), float(e.std())
        ax.hist(np.clip(e, -r, r), bins=bins, color=style.ESTIMATE, alpha=0.75)
        ax.axvline(0, color="gray", lw=0.8)
        ax.axvline(mean, color=style.BAD, lw=2, label=f"mean {mean * 100:+.2f} cm")
        ax.axvspan(mean - std, mean + std, color=style.BAD, alpha=0.12, label=f"mean +- std ({std * 100:.2f} cm)")
        worst = " (the widest)" if i == int(np.argmax(stds)) else ""
        ax.set_title(f"{'xyz'[i]}: std {std * 100:.2f} cm, rmse {np.sqrt(np.mean(e ** 2)) * 100:.2f} cm{worst}",
                     fontsize=10)
        ax.set_xlabel(f"error {'xyz'[i]} (m)")
        ax.legend(loc="upper left", fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("poses")
    style.title(fig, data, "Position error per axis (seed fig. 5.6-5.7)",
                f"same scale on every axis; {_scored_note(pe)}")
    return fig
