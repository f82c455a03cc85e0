"""Figures of a run (`uwbloc plot`), the seed's chapter 5 for every recording:

    data = load_recording("rec/")                 # or replay_data(...) for a replay's files
    rendered = plot_run(data, "rec/", "png")      # one file per figure and rec/index.html

Modules: data (reading), analysis (the numbers behind the figures), one module per figure
family (trajectory, error, attitude, distances, animate, tuning), render (the list of
figures), page (the HTML). Matplotlib runs on Agg canvases only: no display needed, and it is
imported only when something is drawn, so every other command starts without it.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from .data import RunData, load_recording, replay_data

if TYPE_CHECKING:
    from .render import Rendered

FORMATS = ("png", "svg", "pdf")

__all__ = ["RunData", "load_recording", "replay_data", "plot_run", "FORMATS"]


def plot_run(data: RunData, out: str, fmt: str = "png", animate: str | None = None) -> Rendered:
    """Every figure into `out` (skipped ones say why), and the summary page out/index.html."""
    if fmt not in FORMATS:
        raise ValueError(f"format {fmt!r} is not one of {', '.join(FORMATS)}")
    from .page import write_index
    from .render import render_all

    rendered = render_all(data, out, fmt, animate)
    write_index(data, rendered)
    return rendered
