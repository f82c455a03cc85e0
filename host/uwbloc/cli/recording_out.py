"""`--out DIR` of `sim` and `run`: where a recording may go."""
from __future__ import annotations

from pathlib import Path

from uwbloc.fileio import prepare_recording_dir


def recording_files() -> list[str]:
    """Every file a recording and its figures consist of (what --force removes)."""
    from uwbloc.plots import FORMATS
    from uwbloc.plots.render import figure_names
    from uwbloc.recording import COLUMNS

    return [*COLUMNS, "meta.json", "anchors.yaml", "metrics.json", "index.html",
            *(f"{n}.{ext}" for n in figure_names() for ext in FORMATS), "trajectory.gif", "trajectory.mp4"]


def prepare_out(folder: str, force: bool) -> None:
    """A recording goes into a new or empty folder, or over an older recording with --force
    (its files removed first, figures included, so no stale file stays beside the new ones)."""
    from uwbloc.recording import is_recording

    d = Path(folder)
    busy = d.is_dir() and any(d.iterdir())
    prepare_recording_dir(folder, force, recording_files() if busy else (), is_recording(folder))
