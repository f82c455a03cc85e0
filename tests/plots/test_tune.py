"""`uwbloc tune`: every candidate is scored exactly as `uwbloc replay --truth` scores it, the
search finds settings at least as accurate as where it started, and what `--write` stores
reads back with `load_host_config` and reproduces the tuned accuracy in `uwbloc replay`."""
from __future__ import annotations

import json
import math
import shutil
from pathlib import Path
from typing import Any

import pytest

from uwbloc.cli.main import main
from uwbloc.estimate.config import LocalizerConfig
from uwbloc.host_settings import load_host_config, parse_host
from uwbloc.pipeline.runner import HostSettings
from uwbloc.recording import load_ranges_and_truth
from uwbloc.replay import run_replay
from uwbloc.tune import BY_METHOD, tune_recording, write_config
from uwbloc.tune.evaluate import Evaluator, Score
from uwbloc.tune.params import Param, value_of, with_values
from uwbloc.tune.search import coordinate_search


def replay_metrics(recording: Path, settings: HostSettings, tmp_path: Path) -> dict[str, Any]:
    anchors, log, truth = load_ranges_and_truth(recording)
    return run_replay(anchors, log, settings, tmp_path / "est.csv", truth.at)


@pytest.mark.parametrize("method", sorted(BY_METHOD))
def test_a_candidate_is_scored_as_uwbloc_replay_scores_it(recording: Path, tmp_path: Path, method: str) -> None:
    anchors, log, truth = load_ranges_and_truth(recording)
    evaluator = Evaluator(anchors, log, truth.at, parse_host({}))  # batches captured with the ekf
    evaluator.check_reproduces_capture()
    changed = {p.key: p.clip(value_of(LocalizerConfig(), p.key) * 2) for p in BY_METHOD[method]}
    settings = parse_host(with_values({"method": method}, changed))
    score = evaluator.score(settings.localizer)
    expected = replay_metrics(recording, settings, tmp_path)
    assert score.metrics["rmse_m"] == expected["rmse_m"]
    assert score.metrics["p95_m"] == expected["p95_m"] and score.scored == expected["count"]


def test_params_are_keys_the_config_accepts_at_both_bounds() -> None:
    for method, params in BY_METHOD.items():
        for p in params:
            for v in (p.lo, p.hi):
                cfg = LocalizerConfig.from_mapping(with_values({"method": method}, {p.key: v}))
                assert value_of(cfg, p.key) == v


def test_coordinate_search_finds_a_known_minimum_and_profiles_it() -> None:
    a, b = Param("a", "a", 1e-3, 1e3), Param("b", "b", 1e-3, 1e3)
    target = {"a": 8.0, "b": 0.125}

    def evaluate(v: dict[str, float]) -> Score:
        err = sum(math.log2(v[k] / target[k]) ** 2 for k in target) + 1.0
        return Score(err, {}, 1)

    r = coordinate_search((a, b), {"a": 1.0, "b": 1.0}, evaluate, max_passes=10)
    assert r.converged and r.best == target and r.best_score.objective == 1.0
    assert r.start_score.objective == 19.0
    for key in ("a", "b"):  # the last pass swept each parameter around the final point
        values = [v for v, _ in r.sweeps[key]]
        assert target[key] in values and min(values) < target[key] < max(values)
        assert min(r.sweeps[key], key=lambda p: math.inf if p[1] is None else p[1])[0] == target[key]


def test_tuning_the_seed_method_is_at_least_as_good_and_writes_back(recording: Path, tmp_path: Path) -> None:
    result = tune_recording(recording, {}, "seed", max_passes=1)
    s = result.search
    assert s.best_score.objective <= s.start_score.objective
    assert set(s.best) == {p.key for p in BY_METHOD["seed"]}
    assert s.start["distance_filter.w"] == LocalizerConfig().distance_filter.w
    path = tmp_path / "tuned.yaml"
    write_config(path, result)
    settings = load_host_config(str(path))
    assert settings.localizer.method == "seed"
    for key, value in s.best.items():
        assert value_of(settings.localizer, key) == value
    replayed = replay_metrics(recording, settings, tmp_path)
    assert replayed["rmse_m"]["3d"] == s.best_score.objective  # the same number, not a close one


def test_uwbloc_tune_end_to_end(recording: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg, js = tmp_path / "tuned.yaml", tmp_path / "tune.json"
    assert main(["tune", str(recording), "--max-passes", "1", "--write", str(cfg), "--json", str(js),
                 "--out", str(tmp_path)]) == 0
    out, err = capsys.readouterr()
    assert "pass 1" in err and "rmse" in out  # progress on stderr, result on stdout
    result = json.loads(js.read_text())
    assert result["method"] == "ekf"  # the recording's scenario does not say: the default method
    assert result["after"]["rmse_m"]["3d"] <= result["before"]["rmse_m"]["3d"]
    assert set(result["parameters"]) == {p.key for p in BY_METHOD["ekf"]}
    assert (tmp_path / "tune_ekf.png").stat().st_size > 20_000
    est = tmp_path / "est.csv"
    assert main(["replay", "--quiet", "--no-plots", "--anchors", str(recording / "anchors.yaml"), "--ranges",
                 str(recording / "ranges.csv"), "--truth", str(recording / "truth.csv"), "--out", str(est),
                 "--config", str(cfg), "--json", str(tmp_path / "replay.json")]) == 0
    replayed = json.loads((tmp_path / "replay.json").read_text())
    assert replayed["rmse_m"]["3d"] == result["after"]["rmse_m"]["3d"]
    scenario_host = json.loads((recording / "meta.json").read_text())["scenario"]["host"]
    assert load_host_config(str(cfg)).attitude == parse_host(scenario_host).attitude  # the run's own settings kept


def test_tune_needs_the_ranging_log_and_truth(no_truth_recording: Path, recording: Path, tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["tune", str(no_truth_recording)]) == 2
    assert "ranges.csv: missing" in capsys.readouterr().err
    rec = tmp_path / "rec"
    shutil.copytree(recording, rec, ignore=shutil.ignore_patterns("*.png", "*.html"))
    (rec / "truth.csv").write_text("t_ms,x_m,y_m,z_m,roll_deg,pitch_deg,yaw_deg\n")
    assert main(["tune", str(rec)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "truth.csv" in err and "ground truth" in err
    # truth from another time (a motion-capture log on the wrong clock): nothing to score
    lines = (recording / "truth.csv").read_text().splitlines()
    shifted = [lines[0]] + [f"{float(row.split(',')[0]) + 1e6:.3f}," + row.split(",", 1)[1] for row in lines[1:]]
    (rec / "truth.csv").write_text("\n".join(shifted) + "\n")
    assert main(["tune", str(rec), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "truth.csv's time span" in err, err


def test_a_candidate_that_drops_poses_is_refused(recording: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    real = Evaluator.score

    def silent_when_tight(self: Evaluator, config: LocalizerConfig) -> Score:
        s = real(self, config)
        if config.ekf.gate_sigma < 4.0:  # pretend a tight gate scores half the poses, and those well
            return Score(s.objective / 10, s.metrics, s.scored // 2)
        return s

    monkeypatch.setattr(Evaluator, "score", silent_when_tight)
    result = tune_recording(recording, {}, "ekf", max_passes=1)
    assert result.search.best["ekf.gate_sigma"] >= 4.0
    assert all(e is None for v, e in result.search.sweeps["ekf.gate_sigma"] if v < 4.0)
