"""Seed fig. 5.1-5.3: the estimated trajectory against ground truth among the anchors, and the
three coordinates over time."""
from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure

from . import style
from .analysis import Skip, estimates_xyz, position_errors
from .data import RunData


def _accuracy_line(data: RunData) -> str:
    try:
        s = position_errors(data).stats
    except Skip:
        return "no ground truth: estimate only"
    return (f"rmse x {s.rmse_x * 100:.1f}, y {s.rmse_y * 100:.1f}, z {s.rmse_z * 100:.1f}, "
            f"3d {s.rmse_3d * 100:.1f} cm")


def draw_anchors(ax: Any, data: RunData, three_d: bool) -> None:  # an Axes, or an Axes3D (other signatures)
    pos = data.anchors.positions
    if three_d:
        ax.scatter(pos[:, 0], pos[:, 1], pos[:, 2], marker="^", s=90, color=style.ANCHOR, edgecolor="black",
                   label="anchors", depthshade=False)
        for a, p in zip(data.anchors.ids, pos):
            ax.text(p[0], p[1], p[2] + 0.12, f"A{a}", fontsize=10, fontweight="bold", ha="center")
    else:
        ax.scatter(pos[:, 0], pos[:, 1], marker="^", s=90, color=style.ANCHOR, edgecolor="black", label="anchors",
                   zorder=5)
        for a, p in zip(data.anchors.ids, pos):
            ax.annotate(f"A{a} (z {p[2]:.1f} m)", (p[0], p[1]), textcoords="offset points", xytext=(6, 6),
                        fontsize=9, fontweight="bold")


def room_limits(data: RunData, *tracks: np.ndarray) -> np.ndarray:
    """(3, 2) limits holding the anchors and tracks, with a margin, for equal-scale axes."""
    pts = np.vstack([data.anchors.positions, *[t for t in tracks if len(t)]])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.08 * max(float((hi - lo).max()), 1.0)
    return np.column_stack([lo - pad, hi + pad])


def plot_trajectory(data: RunData) -> Figure:
    t, est = estimates_xyz(data)
    truth = data.truth.position_at(t) if data.truth is not None else np.empty((0, 3))
    truth = truth[np.all(np.isfinite(truth), axis=1)] if len(truth) else truth
    fig = style.new_figure(13, 6.5)
    grid = fig.add_gridspec(1, 2, width_ratios=(1.35, 1))
    ax = fig.add_subplot(grid[0], projection="3d")
    top = fig.add_subplot(grid[1])
    lim = room_limits(data, est, truth)
    if len(truth):
        ax.plot(*truth.T, color=style.TRUTH, lw=1.6, label="truth")
        top.plot(truth[:, 0], truth[:, 1], color=style.TRUTH, lw=1.6, label="truth")
    ax.plot(*est.T, color=style.ESTIMATE, lw=0.9, alpha=0.85, label="estimate")
    top.plot(est[:, 0], est[:, 1], color=style.ESTIMATE, lw=0.9, alpha=0.85, label="estimate")
    ax.scatter(est[0, 0], est[0, 1], est[0, 2], color="tab:green", s=40, label=f"start (t = {t[0] - data.t0:.1f} s)",
               depthshade=False)
    top.scatter(est[0, 0], est[0, 1], color="tab:green", s=40, zorder=6, label="start")
    draw_anchors(ax, data, True)
    draw_anchors(top, data, False)
    ax.set(xlim=lim[0], ylim=lim[1], zlim=(min(lim[2, 0], 0.0), lim[2, 1]),
           xlabel="x (m)", ylabel="y (m)", zlabel="z (m)", title="3D view")
    ax.set_box_aspect(tuple(np.ptp(np.array([lim[0], lim[1], (min(lim[2, 0], 0.0), lim[2, 1])]), axis=1)))
    ax.view_init(elev=24, azim=-58)
    ax.legend(loc="upper left", fontsize=9)
    top.set(xlim=lim[0], ylim=lim[1], xlabel="x (m)", ylabel="y (m)", title="seen from above (key as in the 3D view)")
    top.set_aspect("equal")
    top.grid(alpha=0.3)
    style.title(fig, data, "Trajectory: estimate against truth (seed fig. 5.1-5.3)", _accuracy_line(data))
    return fig


def plot_position_time(data: RunData) -> Figure:
    t, est = estimates_xyz(data)
    fig = style.new_figure(12, 8)
    axes = fig.subplots(3, 1, sharex=True)
    tru = data.truth.position_at(t) if data.truth is not None else None
    stats = None
    try:
        stats = position_errors(data).stats
    except Skip:
        pass
    for i, (ax, name) in enumerate(zip(axes, "xyz")):
        if tru is not None:
            ax.plot(t - data.t0, tru[:, i], color=style.TRUTH, lw=1.4, label="truth")
        ax.plot(t - data.t0, est[:, i], color=style.ESTIMATE, lw=0.8, label="estimate")
        label = f"{name}" + (f": rmse {getattr(stats, 'rmse_' + name) * 100:.1f} cm" if stats else "")
        ax.set_title(label, loc="left", fontsize=10)
        ax.set_ylabel(f"{name} (m)")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=9)
    axes[-1].set_xlabel("time since the start of the recording (s)")
    style.title(fig, data, "Position over time", _accuracy_line(data))
    return fig
