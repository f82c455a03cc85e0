"""The figures of a simulated arena with several Crazyflies (`uwbloc sim --out` of a scenario
with `tags:`): each Crazyflie's folder is a recording of its own and gets its own figures and
page; the arena's folder gets two figures of all of them (their paths from above, the air's
busy share per second) and an index.html with a line per Crazyflie, linking to its page."""
from __future__ import annotations

import html
from pathlib import Path
from typing import Any

import numpy as np

from uwbloc.fileio import write_text_atomic
from uwbloc.recording import InputError, arena_tags, read_table

from . import style
from .data import RunData, load_recording, read_metrics
from .page import _CSS, _cm, _num, _rows

ARENA_FIGURES = (("arena_paths", "every Crazyflie's path from above: estimate (colour) against truth (grey)"),
                 ("airtime", "share of each second the air carried a frame (all Crazyflies and anchors)"))


def load_arena(folder: str | Path) -> tuple[dict[str, RunData], dict[str, Any] | None, np.ndarray | None]:
    """Each Crazyflie's recording, the arena's metrics.json (None if absent) and its airtime.csv
    as (t_s, busy_share) rows (None if absent)."""
    d = Path(folder)
    names = arena_tags(d)
    if names is None:
        raise InputError(f"{d}: not the recording of an arena with several Crazyflies")
    runs = {name: load_recording(d / name) for name in names}
    metrics = read_metrics(d)
    air = None
    if (d / "airtime.csv").is_file():
        table = read_table(d / "airtime.csv", "airtime.csv")
        air = np.column_stack([table.t, table["busy_share"]]) if len(table) else None
    return runs, metrics, air


def plot_arena_paths(runs: dict[str, RunData]) -> Any:
    fig = style.new_figure(7.0, 6.0)
    ax = fig.add_subplot()
    first = next(iter(runs.values()))
    anchors = first.anchors.positions
    ax.scatter(anchors[:, 0], anchors[:, 1], marker="^", color=style.ANCHOR, label="anchors")
    for aid, p in zip(first.anchors.ids, anchors):
        ax.annotate(f"A{aid}", (p[0], p[1]), textcoords="offset points", xytext=(4, 4), fontsize=8)
    for k, (name, run) in enumerate(runs.items()):
        color = f"C{k % 10}"
        if run.truth is not None:
            ax.plot(run.truth.xyz[:, 0], run.truth.xyz[:, 1], color="0.6", lw=0.8)
        if run.estimates is not None and len(run.estimates):
            ax.plot(run.estimates["x_m"], run.estimates["y_m"], color=color, lw=0.9, label=name)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best", fontsize=8)
    fig.suptitle("every Crazyflie from above: estimate against truth (grey)")
    return fig


MAX_BARS = 600  # seconds of airtime drawn as bars; a longer flight as one stepped outline


def plot_airtime(air: np.ndarray, metrics: dict[str, Any] | None) -> Any:
    fig = style.new_figure(8.0, 3.5)
    ax = fig.add_subplot()
    if len(air) <= MAX_BARS:
        ax.bar(air[:, 0], air[:, 1] * 100, width=0.9, align="edge", color=style.ESTIMATE)
    else:  # a long flight: one outline, not a bar per second (drawing time stays bounded)
        ax.fill_between(air[:, 0], air[:, 1] * 100, step="post", color=style.ESTIMATE, lw=0)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("air busy (% of the second)")
    ax.set_ylim(0, 100)
    frames = (metrics or {}).get("frames") or {}
    detail = f", {frames['collisions']} collisions" if "collisions" in frames else ""
    fig.suptitle(f"airtime use{detail}")
    return fig


def _tag_rows(metrics: dict[str, Any] | None, names: list[str]) -> str:
    tags = (metrics or {}).get("tags") or {}
    rows = []
    for name in names:
        t = tags.get(name) or {}
        slots = t.get("slots") or {}
        r, b = t.get("rmse_m") or {}, t.get("crlb_rmse_m") or {}
        rows.append((name, f"{slots['slot']} of {slots['slot_count']}" if slots.get("slot_count") else "-",
                     _cm(r.get("3d")), _cm(t.get("p95_m")), _cm(b.get("3d")), _num(t.get("update_rate_hz")),
                     _num(t.get("fresh_update_rate_hz"))))
    table = _rows(rows, ("Crazyflie", "slot", "rmse 3d (cm)", "p95 (cm)", "bound (cm)", "updates/s", "fresh/s"))
    # each name links to its own page
    for name in names:
        cell = f"<td>{html.escape(name)}</td>"
        table = table.replace(cell, f'<td><a href="{html.escape(name)}/index.html">{html.escape(name)}</a></td>', 1)
    return table


def write_arena_index(out: Path, names: list[str], metrics: dict[str, Any] | None,
                      figures: list[tuple[str, str, Path]]) -> Path:
    air = (metrics or {}).get("airtime") or {}
    frames = (metrics or {}).get("frames") or {}
    facts = []
    if air:
        facts.append(("air busy, whole run / busiest second", f"{air.get('overall', 0) * 100:.1f}% / "
                                                              f"{air.get('peak', 0) * 100:.1f}%"))
    if frames:
        facts.append(("frames on the air, collisions", f"{frames.get('on_air', '-')}, {frames.get('collisions', '-')}"))
    if metrics and "out_of_slot" in metrics:
        facts.append(("PINGs the anchors refused out of slot", str(metrics["out_of_slot"])))
    figs = "".join(f'<figure><a href="{html.escape(p.name)}"><img src="{html.escape(p.name)}" alt="{name}"></a>'
                   f"<figcaption>{html.escape(caption)}</figcaption></figure>" for name, caption, p in figures)
    title = html.escape(f"uwbloc: {out.resolve().name} ({len(names)} Crazyflies)")
    page = (f"<!doctype html><html><head><meta charset=utf-8><title>{title}</title><style>{_CSS}</style></head>"
            f"<body><h1>{title}</h1><h2>Crazyflies</h2>{_tag_rows(metrics, names)}"
            + (f"<h2>the air</h2>{_rows(facts, ('', ''))}" if facts else "")
            + f"<h2>figures</h2>{figs}</body></html>\n")
    path = out / "index.html"
    write_text_atomic(path, page)
    return path


def render_arena(runs: dict[str, RunData], metrics: dict[str, Any] | None, air: np.ndarray | None, out: Path,
                 fmt: str) -> tuple[list[tuple[str, str, Path]], list[tuple[str, str]]]:
    """The arena's own figures: drawn ones as (name, caption, path), and skipped ones with why."""
    drawn, skipped = [], []
    for name, caption in ARENA_FIGURES:
        if name == "airtime" and air is None:
            skipped.append((name, "no airtime.csv in the recording"))
            continue
        fig = plot_arena_paths(runs) if name == "arena_paths" else plot_airtime(air, metrics)  # type: ignore[arg-type]
        drawn.append((name, caption, style.save(fig, out / f"{name}.{fmt}")))
    return drawn, skipped
