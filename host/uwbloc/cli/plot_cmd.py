"""`uwbloc plot`: the figures of a recording (seed ch. 5) and its summary page, index.html."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any, TextIO

from uwbloc.fileio import make_folder
from uwbloc.plots import FORMATS, RunData, load_recording, plot_run


def add_parser(sub: Any) -> None:
    p = sub.add_parser("plot", help="draw the figures of a recording and an HTML summary page",
                       description="Draw every figure of a recording (`uwbloc sim --out` or `run --out`): trajectory "
                                   "against truth, error cloud and histograms, attitude, distances with bad readings, "
                                   "corrected and filtered distances, measured against true distances; and "
                                   "index.html with the metrics. Figures whose data the recording lacks (no truth "
                                   "in a real flight) are skipped with a note.")
    p.add_argument("recording", metavar="RECORDING", help="the recording folder")
    p.add_argument("--out", metavar="DIR", help="where to write the figures (default: the recording folder)")
    p.add_argument("--format", choices=FORMATS, default="png", help="image format (default png)")
    p.add_argument("--animate", nargs="?", const="auto", choices=("auto", "gif", "mp4"),
                   help="also write the trajectory animated: gif (Pillow) or mp4 (needs ffmpeg); "
                        "without a value mp4 when ffmpeg is installed, else gif")
    p.add_argument("--quiet", action="store_true", help="print only what was skipped")
    p.set_defaults(func=run)


def write_plots(data: RunData, out: str | Path, fmt: str = "png", animate: str | None = None,
                listing: bool = True, quiet: bool = False, stream: TextIO | None = None) -> None:
    """Draw, write index.html, and say where (each file with `listing`) and what was skipped."""
    stream = stream if stream is not None else (sys.stdout if listing else sys.stderr)
    from uwbloc.plots.animate import default_kind

    wall0 = time.perf_counter()
    kind = default_kind() if animate == "auto" else animate
    rendered = plot_run(data, str(out), fmt, kind)
    if not quiet:
        n = len(rendered.figures) + (rendered.animation is not None)
        print(f"figures: {n} and a summary page, {rendered.out / 'index.html'} ({time.perf_counter() - wall0:.1f} s)",
              file=stream)
        for spec, path in rendered.figures if listing else ():
            print(f"  {path.name:<26} {spec.caption}", file=stream)
        if listing and rendered.animation is not None:
            print(f"  {rendered.animation.name:<26} the trajectory, animated", file=stream)
    for name, why in rendered.skipped:
        print(f"  skipped {name}: {why}", file=stream)


def replay_plots_dir(estimates: str | Path) -> Path:
    """A replay's figures go beside its estimates file, in a folder of their own (OUT_plots/),
    so replaying into a recording folder does not overwrite the recording's figures."""
    p = Path(estimates)
    return p.with_name(f"{p.stem}_plots")


def plot_recording(folder: str | Path, out: str | Path, fmt: str = "png", animate: str | None = None,
                   listing: bool = True, quiet: bool = False) -> None:
    """A recording's figures; an arena's with several Crazyflies gets them per Crazyflie, in its
    folder, and the arena's own page above them."""
    from uwbloc.plots.arena import load_arena, render_arena, write_arena_index
    from uwbloc.recording import arena_tags

    if arena_tags(folder) is None:
        data = load_recording(folder)  # read before any folder is made
        write_plots(data, make_folder(out, "--out"), fmt, animate, listing=listing, quiet=quiet)
        return
    stream = sys.stdout if listing else sys.stderr
    runs, metrics, air = load_arena(folder)
    out = make_folder(out, "--out")
    for name, data in runs.items():
        if not quiet:
            print(f"{name}:", file=stream)
        write_plots(data, make_folder(out / name, "--out"), fmt, animate, listing=listing, quiet=quiet, stream=stream)
    drawn, skipped = render_arena(runs, metrics, air, out, fmt)
    index = write_arena_index(out, list(runs), metrics, drawn)
    if not quiet:
        print(f"the arena: {len(drawn)} figures and a page linking every Crazyflie's, {index}", file=stream)
    for name, why in skipped:
        print(f"  skipped {name}: {why}", file=stream)


def run(args: argparse.Namespace) -> int:
    plot_recording(args.recording, args.out or args.recording, args.format, args.animate, quiet=args.quiet)
    return 0
