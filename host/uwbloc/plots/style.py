"""One look for every figure: an Agg canvas per figure (no display, no pyplot state), anchor
colours that stay the same from figure to figure, titles that name the run."""
from __future__ import annotations

import io
import math
from pathlib import Path
from typing import Literal

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from uwbloc.fileio import write_bytes_atomic

from .data import RunData

DPI = 110
TRUTH = "black"
ESTIMATE = "tab:blue"
RAW = "tab:orange"
CORRECTED = "tab:green"
BAD = "tab:red"
ANCHOR = "tab:red"
# Distinct from ESTIMATE and BAD so a per-anchor line never looks like one of them.
_ANCHOR_COLORS = ("#1b9e77", "#7570b3", "#e6ab02", "#66a61e", "#a6761d", "#e7298a", "#666666",
                  "#17becf", "#8c564b", "#bcbd22", "#9467bd", "#2ca02c", "#ff7f0e", "#1f3b73",
                  "#b15928", "#6a3d9a")


def new_figure(width_in: float, height_in: float, layout: Literal["constrained"] | None = "constrained") -> Figure:
    """layout None for animations: a constrained layout is solved again on every frame."""
    fig = Figure(figsize=(width_in, height_in), dpi=DPI, layout=layout)
    FigureCanvasAgg(fig)  # Agg, explicitly: headless, and no global backend switch for library users
    return fig


def anchor_color(data: RunData, anchor_id: int) -> str:
    return _ANCHOR_COLORS[data.anchors.index(anchor_id) % len(_ANCHOR_COLORS)]


def title(fig: Figure, data: RunData, what: str, detail: str = "") -> None:
    text = f"{what} - {data.name} ({data.source})"
    fig.suptitle(text + (f"\n{detail}" if detail else ""), fontsize=12)


def cm(x: float) -> str:
    return f"{x * 100:+.1f} cm" if x == x else "-"


def save(fig: Figure, path: Path) -> Path:
    image = io.BytesIO()
    fig.savefig(image, format=path.suffix[1:])
    write_bytes_atomic(path, image.getvalue())  # a crash leaves the old figure or the new one
    return path


def grid_shape(n: int) -> tuple[int, int]:
    """Rows and columns of a grid of n per-anchor panels."""
    cols = 2 if n <= 8 else 4
    return math.ceil(n / cols), cols


def finish_grid(axes: np.ndarray, used: int, cols: int, xlabel: str) -> None:
    """Hide the panels a grid does not need; label the x axis on the bottom row of those it does."""
    for ax in axes[used:]:
        ax.set_visible(False)
    for ax in axes[max(0, used - cols):used]:
        ax.set_xlabel(xlabel)
