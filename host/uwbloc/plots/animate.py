"""Seed 5.1's animated trajectory: the estimate and the truth drawn as the flight goes, to see
where and when they part. gif through Pillow, mp4 through ffmpeg when it is installed."""
from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
from matplotlib import animation

from uwbloc.fileio import atomic_path

from . import style
from .analysis import Skip, estimates_xyz
from .data import RunData
from .trajectory import draw_anchors, room_limits

FRAMES = 80    # enough to follow the flight; each frame is a full redraw (~0.1 s)
FPS = 10
TAIL_S = 3.0   # seconds of track behind the current point


def writer_for(kind: str) -> animation.AbstractMovieWriter:
    if kind == "mp4":
        if shutil.which("ffmpeg") is None:
            raise Skip("mp4 needs ffmpeg on the PATH, which is not installed: use --animate gif")
        return animation.FFMpegWriter(fps=FPS)
    if kind == "gif":
        return animation.PillowWriter(fps=FPS)
    raise Skip(f"no writer for {kind!r}: use gif or mp4")


def default_kind() -> str:
    return "mp4" if shutil.which("ffmpeg") is not None else "gif"


def animate_trajectory(data: RunData, path: Path) -> Path:
    writer = writer_for(path.suffix[1:])
    t, est = estimates_xyz(data)
    tru = data.truth.position_at(t) if data.truth is not None else None
    fig = style.new_figure(7, 6, layout=None)
    ax = fig.add_subplot(projection="3d")
    fig.subplots_adjust(left=0.02, right=0.95, bottom=0.04, top=0.88)
    lim = room_limits(data, est, tru[np.all(np.isfinite(tru), axis=1)] if tru is not None else est)
    ax.set(xlim=lim[0], ylim=lim[1], zlim=(min(lim[2, 0], 0.0), lim[2, 1]), xlabel="x (m)", ylabel="y (m)",
           zlabel="z (m)")
    ax.set_box_aspect(tuple(np.ptp(np.array([lim[0], lim[1], (min(lim[2, 0], 0.0), lim[2, 1])]), axis=1)))
    draw_anchors(ax, data, True)
    truth_line = truth_dot = None
    if tru is not None:  # first, so the estimate is drawn over it
        (truth_line,) = ax.plot([], [], [], color=style.TRUTH, lw=1.4, label="truth")
        (truth_dot,) = ax.plot([], [], [], "o", color=style.TRUTH, ms=5)
    (est_line,) = ax.plot([], [], [], color=style.ESTIMATE, lw=1.2, label="estimate")
    (est_dot,) = ax.plot([], [], [], "o", color=style.ESTIMATE, ms=6)
    ax.legend(loc="upper left", fontsize=9)
    style.title(fig, data, "Trajectory, animated")
    frames = np.unique(np.linspace(0, len(t) - 1, min(FRAMES, len(t))).astype(int))

    def draw(i: int) -> list:
        lo = int(np.searchsorted(t, t[i] - TAIL_S))
        seg = slice(lo, i + 1)
        est_line.set_data_3d(est[seg, 0], est[seg, 1], est[seg, 2])
        est_dot.set_data_3d(est[i:i + 1, 0], est[i:i + 1, 1], est[i:i + 1, 2])
        if tru is not None and truth_line is not None and truth_dot is not None:
            truth_line.set_data_3d(tru[seg, 0], tru[seg, 1], tru[seg, 2])
            truth_dot.set_data_3d(tru[i:i + 1, 0], tru[i:i + 1, 1], tru[i:i + 1, 2])
        ax.set_title(f"t = {t[i] - data.t0:5.1f} s", fontsize=10)
        return [est_line, est_dot]

    anim = animation.FuncAnimation(fig, draw, frames=frames, blit=False)
    with atomic_path(path) as tmp:  # a crash leaves the old animation or the new one
        anim.save(str(tmp), writer=writer, dpi=80)
    return path
