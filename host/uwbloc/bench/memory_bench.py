"""Constant memory of the host daemon: `uwbloc run --uri sim://?fast` (the daemon's own loop on
simulated time) in a fresh process, its resident memory after 60 s of flight (the baseline: the
program loaded and every cache warm) against the end of the run. Target: the end within 10 %."""
from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

TARGET_RATIO = 1.10


def run(report: Callable[[str], None], seconds: float = 3600.0) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "m.json"
        cmd = [sys.executable, "-m", "uwbloc", "run", "--uri", "sim://?fast", "--duration", f"{seconds:g}",
               "--quiet", "--json", str(out)]
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0 or not out.exists():
            raise RuntimeError(f"`{' '.join(cmd[1:])}` failed: {done.stderr.strip()[-300:]}")
        m = json.loads(out.read_text())
    mem = m.get("memory_mb") or {}
    early, end = mem.get("after_60s"), mem.get("end")
    if early is None or end is None:
        raise RuntimeError("resident memory is not measurable here (Linux /proc) or the run was shorter than 60 s")
    ratio = end / early
    report(f"memory: the daemon on sim://?fast, {seconds:g} s simulated in {m['wall_s']:.0f} s: resident "
           f"{early:.1f} MB after 60 s, {end:.1f} MB at the end: ratio {ratio:.3f} (target <= {TARGET_RATIO:.2f})")
    return {"memory": {"seconds": seconds, "after_60s_mb": early, "end_mb": end, "ratio": ratio,
                       "poses": m["poses"], "wall_s": m["wall_s"]}}
