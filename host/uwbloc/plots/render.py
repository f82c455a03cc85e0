"""Every figure of a run, one file each, skipping (with a note) those whose data the run lacks."""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from matplotlib.figure import Figure

from . import style
from .analysis import Skip
from .animate import animate_trajectory
from .attitude import plot_attitude
from .bias import plot_bias_elevation
from .data import RunData
from .distances import plot_distances, plot_distances_filtered, plot_distances_truth
from .error import plot_error_cloud, plot_error_histograms
from .trajectory import plot_position_time, plot_trajectory



@dataclass(frozen=True)
class FigureSpec:
    name: str                      # file stem
    caption: str                   # what a reader sees in it
    draw: Callable[[RunData], Figure]


FIGURES: tuple[FigureSpec, ...] = (
    FigureSpec("trajectory", "3D trajectory of the estimate against ground truth, anchors labelled "
                             "(seed fig. 5.1-5.3)", plot_trajectory),
    FigureSpec("position_time", "x, y and z over time, estimate against truth", plot_position_time),
    FigureSpec("error_cloud", "point cloud of the error vectors with the mean offset marked (seed fig. 5.4-5.5)",
               plot_error_cloud),
    FigureSpec("error_histogram", "error per axis with mean and standard deviation (seed fig. 5.6-5.7)",
               plot_error_histograms),
    FigureSpec("attitude", "onboard roll, pitch, yaw against truth, raw and corrected (seed fig. 5.8-5.9)",
               plot_attitude),
    FigureSpec("distances", "distances per anchor with bad readings, and the share of bad readings per anchor "
                            "(seed fig. 5.12)", plot_distances),
    FigureSpec("distances_filtered", "corrected and filtered distances (seed fig. 5.13)", plot_distances_filtered),
    FigureSpec("distances_truth", "measured against true distances (seed fig. 5.14)", plot_distances_truth),
    FigureSpec("bias_elevation", "range error against the elevation angle per anchor, with the range-bias model "
                                 "when the anchors file has one (docs/calibration.md)", plot_bias_elevation),
)


def figure_names() -> tuple[str, ...]:
    """The file stems of every figure (what a re-recording must not leave behind)."""
    return tuple(spec.name for spec in FIGURES)


@dataclass
class Rendered:
    out: Path
    figures: list[tuple[FigureSpec, Path]] = field(default_factory=list)
    skipped: list[tuple[str, str]] = field(default_factory=list)   # (figure name, why)
    animation: Path | None = None


def render_all(data: RunData, out: str | Path, fmt: str = "png", animate: str | None = None,
               progress: Callable[[str], None] | None = None) -> Rendered:
    """Draw every figure into `out` as `<name>.<fmt>` (a format of FORMATS); animate: None, "gif"
    or "mp4"."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    result = Rendered(out)
    for spec in FIGURES:
        try:
            fig = spec.draw(data)
        except Skip as why:
            result.skipped.append((spec.name, str(why)))
            continue
        result.figures.append((spec, style.save(fig, out / f"{spec.name}.{fmt}")))
        if progress is not None:
            progress(spec.name)
    if animate is not None:
        try:
            result.animation = animate_trajectory(data, out / f"trajectory.{animate}")
        except Skip as why:
            result.skipped.append(("trajectory animation", str(why)))
    return result
