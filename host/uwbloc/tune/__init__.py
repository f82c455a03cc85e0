"""Filter tuning on a recording (seed 5.3): `uwbloc tune`.

    result = tune_recording(folder, base_host_mapping, method="seed")
    write_config(path, result)      # a `host:` file for `uwbloc run/sim/replay --config`

The recording's ranges.csv is replayed once through the host pipeline; every candidate is
scored against truth.csv exactly as `uwbloc replay --truth` scores it (evaluate.py). The
parameters searched are the method's (params.py), by coordinate search (search.py).
"""
from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from uwbloc.configfile import ConfigError
from uwbloc.fileio import write_text_atomic
from uwbloc.host_settings import load_host_config, parse_host
from uwbloc.recording import load_ranges_and_truth

from .evaluate import Evaluator, Score, TuneError
from .params import BY_METHOD, Param, value_of, with_values
from .search import SearchResult, coordinate_search

__all__ = ["TuneError", "TuneResult", "tune_recording", "write_config", "BY_METHOD"]

#: A candidate must score at least this share of the poses the starting settings score.
MIN_POSE_SHARE = 0.99


@dataclass
class TuneResult:
    recording: str
    method: str
    params: tuple[Param, ...]
    base_mapping: dict[str, Any]   # the `host:` mapping tuning started from
    search: SearchResult
    seconds: float

    @property
    def best_mapping(self) -> dict[str, Any]:
        return with_values(self.base_mapping, self.search.best)

    def to_dict(self) -> dict[str, Any]:
        s = self.search

        def acc(score: Score) -> dict[str, Any]:
            m = score.metrics
            return {"rmse_m": m["rmse_m"], "p95_m": m["p95_m"], "max_m": m["max_m"],
                    "mean_error_m": m["mean_error_m"], "scored_poses": score.scored}
        return {
            "recording": self.recording, "method": self.method,
            "parameters": {p.key: {"symbol": p.symbol, "start": s.start[p.key], "chosen": s.best[p.key]}
                           for p in self.params},
            "before": acc(s.start_score), "after": acc(s.best_score),
            "evaluations": s.evaluations, "passes": s.passes, "converged": s.converged,
            "seconds": self.seconds,
            "sweeps": {k: [[v, e] for v, e in pts] for k, pts in s.sweeps.items()},
            "host": self.best_mapping,
        }


def tune_recording(folder: str | Path, base_mapping: dict[str, Any], method: str | None = None,
                   max_passes: int = 4, max_evaluations: int = 200,
                   report: Callable[[str], None] | None = None, base_source: str = "the given settings") -> TuneResult:
    """Tune the localizer of `method` (default: the base mapping's, else ekf) on a recording;
    `base_source` says where base_mapping came from, for the progress lines."""
    t0 = time.perf_counter()
    mapping = dict(base_mapping)
    if method is not None:
        mapping["method"] = method
    base = parse_host(mapping, "host")
    method = base.localizer.method
    params = BY_METHOD[method]
    anchors, log, truth = load_ranges_and_truth(folder)
    evaluator = Evaluator(anchors, log, truth.at, base)
    evaluator.check_reproduces_capture()
    if report is not None:
        report(f"replayed {len(evaluator.batches)} polls of {folder}; tuning method {method} from "
               f"{base_source}: {', '.join(p.symbol for p in params)}")

    baseline: list[int] = []  # poses the starting settings score (the search evaluates them first)

    def evaluate(values: dict[str, float]) -> Score | None:
        try:
            settings = parse_host(with_values(mapping, values), "host")
        except ConfigError:
            return None  # outside what the config accepts (e.g. a cross-check)
        score = evaluator.score(settings.localizer)
        if not baseline:
            baseline.append(score.scored)
        elif score.scored < MIN_POSE_SHARE * baseline[0]:
            return None  # it would win by staying silent where the estimate is hard
        return score

    start = {p.key: value_of(base.localizer, p.key) for p in params}
    result = coordinate_search(params, start, evaluate, max_passes, max_evaluations, report)
    return TuneResult(str(folder), method, params, mapping, result, time.perf_counter() - t0)


def write_config(path: str | Path, result: TuneResult) -> None:
    """The chosen settings as a host settings file; read back and checked against the search."""
    import yaml

    s = result.search
    header = (f"# uwbloc tune: method {result.method}, chosen on {result.recording}\n"
              f"# rmse 3d {s.start_score.objective * 100:.2f} cm with the starting settings, "
              f"{s.best_score.objective * 100:.2f} cm with these ({s.best_score.scored} poses scored)\n"
              f"# read by `uwbloc sim|replay|run --config {Path(path).name}`\n")
    body = yaml.safe_dump({"host": result.best_mapping}, sort_keys=False, default_flow_style=False)
    p = Path(path)
    write_text_atomic(p, header + body)
    back = load_host_config(str(p)).localizer
    expected = parse_host(result.best_mapping, "host").localizer
    if back != expected:
        raise RuntimeError(f"{p} does not read back as the tuned settings")
