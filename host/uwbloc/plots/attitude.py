"""Seed fig. 5.8-5.9: the Crazyflie's own roll, pitch and yaw against truth, as reported (left)
and after the host's corrections, pitch sign and yaw offset (right)."""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from uwbloc.truth import wrap_deg

from . import style
from .analysis import Skip
from .data import RunData

ANGLES = ("roll", "pitch", "yaw")


def plot_attitude(data: RunData) -> Figure:
    att = data.attitude
    if att is None:
        raise Skip("no attitude.csv rows (a replay of ranges has no attitude)")
    t = att.t
    truth = data.truth.attitude_at(t) if data.truth is not None and data.truth.rpy is not None else None
    fig = style.new_figure(14, 9)
    axes = fig.subplots(3, 2, sharex=True, sharey="row")
    for row, name in enumerate(ANGLES):
        for col, (prefix, label, color) in enumerate((("", "onboard, as reported", style.RAW),
                                                      ("corr_", "onboard, corrected", style.CORRECTED))):
            ax = axes[row, col]
            values = att[f"{prefix}{name}_deg"]
            ax.plot(t - data.t0, values, color=color, lw=0.9, label=label)
            if truth is not None:
                ax.plot(t - data.t0, truth[:, row], color=style.TRUTH, lw=1.0, label="truth", zorder=3)
                e = wrap_deg(values - truth[:, row])
                e = e[np.isfinite(e)]
                stats = f": error mean {e.mean():+.2f}, rms {np.sqrt(np.mean(e ** 2)):.2f} deg" if e.size else ""
            else:
                stats = " (no truth)"
            ax.set_title(f"{name}, {label}{stats}", loc="left", fontsize=10)
            ax.set_ylabel(f"{name} (deg)")
            ax.grid(alpha=0.3)
            ax.legend(loc="upper right", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("time since the start of the recording (s)")
    style.title(fig, data, "Attitude: onboard estimate against truth (seed fig. 5.8 raw, 5.9 corrected)")
    return fig
