"""The summary page of a run, DIR/index.html: the metrics table and every figure, by relative
links, so it opens from the file system without a server."""
from __future__ import annotations

import html
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from uwbloc.fileio import write_text_atomic

from .analysis import Skip, position_errors
from .data import RunData
from .render import Rendered

_CSS = """body{font-family:sans-serif;max-width:1400px;margin:1em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:.5em 0 1.5em}td,th{border:1px solid #ccc;padding:.25em .6em;text-align:right}
th{background:#f3f3f3}td:first-child,th:first-child{text-align:left}figure{margin:1.5em 0}
img{max-width:100%;border:1px solid #ddd}figcaption{color:#555;margin:.3em 0}.note{color:#777}"""


def _cm(x: Any) -> str:
    return "-" if x is None else f"{float(x) * 100:.1f}"


def _num(x: Any, fmt: str = ".1f") -> str:
    return "-" if x is None else format(float(x), fmt)


def _rows(rows: Sequence[tuple[str, ...]], header: tuple[str, ...]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def metrics_of(data: RunData) -> tuple[dict[str, Any], str]:
    """metrics.json when the run wrote one, else the accuracy computed from the files."""
    if data.metrics:
        return data.metrics, "metrics.json" if data.source != "replay" else "the replay"
    try:
        return position_errors(data).metrics, "computed from estimates.csv and truth.csv"
    except Skip:
        return {}, "no metrics.json, and no truth to score against"


def metrics_html(m: dict[str, Any]) -> str:
    parts = []
    if "rmse_m" in m:
        r, b = m["rmse_m"], m.get("crlb_rmse_m") or {}
        rmse = (_cm(r.get(k)) for k in ("x", "y", "z", "3d"))
        rows = [("rmse (cm)", *rmse, _cm(m.get("p95_m")), _cm(m.get("max_m")))]
        if b:
            bound = (_cm(b.get(k)) for k in ("x", "y", "z", "3d"))
            rows.append(("Cramer-Rao bound (cm)", *bound, "", ""))
        me = m.get("mean_error_m")
        if me:
            rows.append(("mean error, estimate - truth (cm)", *(_cm(v) for v in me), "", "", ""))
        parts.append(_rows(rows, ("position error", "x", "y", "z", "3d", "p95 3d", "max 3d")))
    timing = []
    if "update_rate_hz" in m:
        timing.append(("updates per second", _num(m["update_rate_hz"])))
    lat = m.get("latency_ms") or {}
    if lat:
        timing.append(("latency p50 / p99 (ms)", f"{_num(lat.get('p50'))} / {_num(lat.get('p99'))}"))
    poll = m.get("poll") or {}
    if poll:
        timing.append(("polls per second, lost replies", f"{_num(poll.get('rate_hz'))}, {poll.get('timeouts', '-')}"))
    if m.get("sim_speed_x") is not None:
        timing.append(("simulation speed", f"{_num(m['sim_speed_x'])}x real time"))
    if timing:
        parts.append(_rows(timing, ("timing", "")))
    anchors = m.get("anchors") or {}
    if anchors:
        rows = []
        for aid, a in anchors.items():
            sr = a.get("success_rate")
            rows.append((f"A{aid}", "-" if sr is None else f"{sr * 100:.1f}%", str(a.get("bad_readings", "-")),
                         str(a.get("corrected", "-")), _cm(a.get("bias_m")), _cm(a.get("std_m"))))
        parts.append(_rows(rows, ("anchor", "success", "bad readings", "corrected", "bias (cm)", "std (cm)")))
    events = m.get("events") or []
    if events:
        items = "".join(f"<li>t = {_num(ev.get('t_s'), '.2f')} s: {html.escape(str(ev.get('message')))}</li>"
                        for ev in events[:50])
        parts.append(f"<h3>anchor events</h3><ul>{items}</ul>")
    return "".join(parts) or "<p class=note>no metrics</p>"


def _embed(path: Path) -> str:
    src = html.escape(path.name)
    if path.suffix == ".pdf":
        return f'<embed src="{src}" type="application/pdf" width="100%" height="700"><br><a href="{src}">{src}</a>'
    if path.suffix == ".mp4":
        return f'<video controls src="{src}" style="max-width:100%"></video>'
    return f'<a href="{src}"><img src="{src}" alt="{src}"></a>'


def write_index(data: RunData, rendered: Rendered) -> Path:
    m, where = metrics_of(data)
    out = rendered.out
    figs = [f"<figure>{_embed(p)}<figcaption>{html.escape(spec.caption)}</figcaption></figure>"
            for spec, p in rendered.figures]
    if rendered.animation is not None:
        figs.append(f"<figure>{_embed(rendered.animation)}<figcaption>the trajectory, animated</figcaption></figure>")
    for p in sorted(out.glob("tune_*.*")):
        if p.suffix in (".png", ".svg", ".pdf"):
            figs.append(f"<figure>{_embed(p)}<figcaption>filter tuning ({html.escape(p.stem)})</figcaption></figure>")
    skipped = "".join(f"<li>{html.escape(n)}: {html.escape(why)}</li>" for n, why in rendered.skipped)
    notes = "".join(f"<li>{html.escape(n)}</li>" for n in data.notes)
    title = html.escape(f"uwbloc: {data.name} ({data.source})")
    page = (f"<!doctype html><html><head><meta charset=utf-8><title>{title}</title><style>{_CSS}</style></head>"
            f"<body><h1>{title}</h1><h2>metrics</h2><p class=note>from {html.escape(where)}</p>{metrics_html(m)}"
            f"<h2>figures</h2>{''.join(figs)}"
            + (f"<h2>not drawn</h2><ul>{skipped}</ul>" if skipped else "")
            + (f"<h2>notes on the files</h2><ul class=note>{notes}</ul>" if notes else "")
            + "</body></html>\n")
    path = out / "index.html"
    write_text_atomic(path, page)
    return path
