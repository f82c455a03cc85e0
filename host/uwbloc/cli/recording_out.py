"""`--out DIR` of `sim` and `run`: where a recording may go."""
from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from uwbloc.fileio import prepare_recording_dir


def recording_files() -> list[str]:
    """Every file a recording and its figures consist of, an arena's own included (what --force
    removes)."""
    from uwbloc.plots import FORMATS
    from uwbloc.plots.arena import ARENA_FIGURES
    from uwbloc.plots.render import figure_names
    from uwbloc.recording import ARENA_COLUMNS, COLUMNS

    figures = (*figure_names(), *(name for name, _ in ARENA_FIGURES))
    return [*COLUMNS, *ARENA_COLUMNS, "meta.json", "anchors.yaml", "metrics.json", "index.html",
            *(f"{n}.{ext}" for n in figures for ext in FORMATS), "trajectory.gif", "trajectory.mp4"]


def prepare_out(folder: str, force: bool, tags: Iterable[str] = ()) -> None:
    """A recording goes into a new or empty folder, or over an older recording with --force
    (its files removed first, figures included, so no stale file stays beside the new ones).
    tags: the Crazyflies of an arena, each recorded in a folder of its own; those of the older
    recording are cleared too."""
    from uwbloc.recording import InputError, arena_tags, is_recording

    d = Path(folder)
    busy = d.is_dir() and any(d.iterdir())
    names = set(tags)
    if busy:
        try:
            names |= set(arena_tags(d) or ())
        except InputError:  # an older arena whose meta.json lists its Crazyflies wrongly: their folders stay
            pass
    inner = {name: is_recording(d / name) for name in sorted(names)} if busy else {}
    prepare_recording_dir(folder, force, recording_files() if busy else (), is_recording(folder), inner)
