"""The figure of `uwbloc tune`: the error against each parameter along the last pass of the
search, with the starting and the chosen value marked."""
from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter

from uwbloc.tune import TuneResult

from . import style


def plot_tuning(result: TuneResult, name: str) -> Figure:
    params = result.params
    s = result.search
    cols = 3 if len(params) > 4 else 2
    rows = math.ceil(len(params) / cols)
    fig = style.new_figure(4.6 * cols, 3.4 * rows + 1.2)
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    for ax, p in zip(axes, params):
        pts = [(v, e) for v, e in s.sweeps.get(p.key, []) if e is not None]
        if pts:
            v, e = np.array(pts).T
            ax.plot(v, e * 100, "o-", color=style.ESTIMATE, ms=4)
        ax.axvline(s.start[p.key], color="gray", ls="--", label=f"start {s.start[p.key]:.3g}")
        ax.axvline(s.best[p.key], color=style.BAD, lw=1.5, label=f"chosen {s.best[p.key]:.3g}")
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())  # log minor labels crowd the axis
        ax.set(xlabel=f"{p.symbol}  [{p.key}]", ylabel="rmse 3d (cm)")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    for ax in axes[len(params):]:
        ax.set_visible(False)
    note = "" if s.converged else " (stopped before converging: the sweeps are of the last pass)"
    fig.suptitle(f"Tuning method {result.method} - {name}\nrmse 3d {s.start_score.objective * 100:.2f} cm -> "
                 f"{s.best_score.objective * 100:.2f} cm, {s.evaluations} settings in {result.seconds:.0f} s; "
                 f"each panel varies one parameter, the others at their chosen values{note}", fontsize=11)
    return fig
