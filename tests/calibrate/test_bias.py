"""Range-bias calibration against truth (`uwbloc calibrate bias`): the fit on synthetic sessions
whose true bias is known (constants, angle patterns, NLOS episodes, heavy-tailed noise), judged
on the held-out part; and the command as a user meets it."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from uwbloc.anchors import load_anchors, save_anchors
from uwbloc.calibrate.bias import BiasCalibration, BiasOptions, fit_bias, pair_with_truth
from uwbloc.range_bias import TERMS, AnchorBias, RangeBiasModel

from .bias_synth import Synth, SynthConfig, session
from .test_calibrate_cli import one_line_error, run, ten_anchor_room


def _fit(s: Synth, **options: object) -> BiasCalibration:
    return fit_bias(s.anchors, pair_with_truth(s.anchors, s.log, s.truth),
                    BiasOptions(**options))  # type: ignore[arg-type]


def _held_rms(cal: BiasCalibration, predicted: np.ndarray) -> float:
    """RMS error after `predicted` on the held-out readings the fit keeps (not NLOS)."""
    keep = cal.held & ~cal.excluded
    return float(np.sqrt(np.mean((cal.session.error_m[keep] - predicted[keep]) ** 2)))


def _true_model(s: Synth) -> RangeBiasModel:
    terms = {a: AnchorBias(**dict(zip(TERMS, map(float, c)))) for a, c in s.terms.items()}  # type: ignore[arg-type]
    return RangeBiasModel.from_terms(terms, dict(zip(s.anchors.ids, s.anchors.positions)))


@pytest.fixture(scope="module")
def flight() -> Synth:
    return session(SynthConfig(duration_s=30.0, seed=3))


@pytest.fixture(scope="module")
def fitted(flight: Synth) -> BiasCalibration:
    return _fit(flight)


def test_angle_patterns_are_found_and_hold_on_the_held_out_part(flight: Synth, fitted: BiasCalibration) -> None:
    cal, ses = fitted, fitted.session
    assert cal.split_default and cal.split_s == pytest.approx(ses.start_s + 2 / 3 * (ses.end_s - ses.start_s))
    truth = _true_model(flight).bias_m(ses.anchor_id, ses.tag)
    constant = _fit(flight, term_sets=(("const_m",),)).predicted_m
    best, ours, const_only = _held_rms(cal, truth), _held_rms(cal, cal.predicted_m), _held_rms(cal, constant)
    assert ours < 1.15 * best, (ours, best)          # as good as knowing the true pattern
    assert ours < 0.6 * const_only, (ours, const_only)  # the angle terms pay on data the fit did not see
    assert cal.held_part is not None and cal.held_part.after_rms_m < 0.3 * cal.held_part.before_rms_m
    assert abs(cal.held_part.after_mean_m) < 0.01
    assert np.mean([len(f.bias.terms) for f in cal.anchors.values()]) >= 3  # +-15 cm patterns: angles chosen
    for f in cal.anchors.values():
        assert f.held_out is not None and abs(f.held_out.after_mean_m) < 0.03


def test_blocked_readings_are_the_excluded_ones(flight: Synth, fitted: BiasCalibration) -> None:
    good = flight.log.distance_mm > 0
    covered = np.all(np.isfinite(flight.truth.position_at(flight.log.t_s[good], 0.25)), 1)
    nlos = flight.nlos[good][covered]
    assert nlos.mean() > 0.05
    assert np.mean(fitted.excluded[nlos]) > 0.9                   # NLOS found ...
    assert np.mean(fitted.excluded[~nlos]) < 0.03                 # ... and little else (t tails)


def test_a_short_slow_session_keeps_to_what_it_can_tell() -> None:
    # 8 s creeping through one corner of the room: little change of angle, so few terms, and the
    # held-out part no worse than with the constant alone.
    s = session(SynthConfig(duration_s=8.0, speed=0.25, seed=4, nlos_enter_hz=0.0))
    cal = _fit(s)
    const_only = _fit(s, term_sets=(("const_m",),))
    assert _held_rms(cal, cal.predicted_m) < 1.05 * _held_rms(cal, const_only.predicted_m)
    assert np.mean([len(f.bias.terms) for f in cal.anchors.values()]) < 3.0


def test_a_crazyflie_that_never_moved_gives_constants() -> None:
    # a session on the take-off pad: every angle term is constant, only the constant can be told
    s = session(SynthConfig(duration_s=8.0, speed=0.0, seed=5, nlos_enter_hz=0.0))
    cal = _fit(s)
    for a, f in cal.anchors.items():
        assert set(f.bias.terms) == {"const_m"}, (a, f.bias.terms)
        assert np.isfinite(cal.predicted_m).all()


def test_a_constant_bias_gives_constants() -> None:
    s = session(SynthConfig(duration_s=20.0, seed=5, pattern_m=0.0))
    cal = _fit(s)
    assert sum(f.bias.terms == ("const_m",) for f in cal.anchors.values()) >= len(cal.anchors) - 2
    for a, f in cal.anchors.items():
        assert f.bias.const_m == pytest.approx(s.terms[a][0], abs=0.025)


def test_a_blocked_fit_part_is_named() -> None:
    # anchor 3 is blocked for almost all of the 7 s before the split, and clear after it: no fit
    # can tell, but the held-out part does, and the report says so
    from uwbloc.calibrate.bias_report import warnings

    s = session(SynthConfig(duration_s=10.0, speed=0.3, seed=2))
    cal = _fit(s)
    assert any(w.startswith("anchor 3: on the held-out part the model does worse than no correction")
               for w in warnings(cal)), warnings(cal)


def test_heavy_nlos_does_not_drag_the_fit() -> None:
    # blocked a third of the time, episodes of 2 s, 0.2-1 m extra path
    s = session(SynthConfig(duration_s=30.0, seed=6, nlos_enter_hz=0.25, nlos_mean_s=2.0))
    assert s.nlos.mean() > 0.25
    cal = _fit(s)
    truth = _true_model(s).bias_m(cal.session.anchor_id, cal.session.tag)
    assert _held_rms(cal, cal.predicted_m) < 1.3 * _held_rms(cal, truth)


# -- the command ------------------------------------------------------------------------------


def _files(tmp_path: Path, s: Synth) -> tuple[Path, Path, Path]:
    anchors, ranges, truth = tmp_path / "anchors.yaml", tmp_path / "ranges.csv", tmp_path / "truth.csv"
    save_anchors(anchors, s.anchors)
    rows = [f"{t * 1e3:.3f},{a},{d / 1000:.3f}" for t, a, d in zip(s.log.t_s, s.log.anchor_id, s.log.distance_mm)]
    ranges.write_text("t_ms,anchor_id,distance_m\n" + "\n".join(rows) + "\n")
    rows = [f"{t * 1e3:.3f},{p[0]:.5f},{p[1]:.5f},{p[2]:.5f}" for t, p in zip(s.truth_t, s.truth_xyz)]
    truth.write_text("t_ms,x_m,y_m,z_m\n" + "\n".join(rows) + "\n")
    return anchors, ranges, truth


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, Path]:
    return _files(tmp_path_factory.mktemp("bias"), session(SynthConfig(duration_s=20.0, seed=7)))


def test_the_command_writes_a_loadable_calibrated_anchors_file(capsys, files, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    anchors, ranges, truth = files
    out, js, fig = tmp_path / "cal.yaml", tmp_path / "cal.json", tmp_path / "bias.png"
    code, stdout, err = run(capsys, ["calibrate", "bias", "--anchors", str(anchors), "--ranges", str(ranges),
                                     "--truth", str(truth), "--out", str(out), "--json", str(js), "--plot", str(fig)])
    assert code == 0, err
    assert "67% of the session, the default" in stdout and "held out" in stdout
    cal = load_anchors(out)
    before = load_anchors(anchors)
    assert cal.ids == before.ids and np.array_equal(cal.positions, before.positions)   # x, y, z untouched
    assert cal.range_bias is not None and set(cal.range_bias.ids) == set(before.ids)
    d = json.loads(js.read_text())
    assert d["output"] == str(out) and d["session"]["split_default"]
    for a, entry in d["anchors"].items():
        assert entry["model"] == cal.range_bias.of(int(a)).to_mapping()           # type: ignore[union-attr]
        assert entry["held_out"]["after"]["rms_m"] < 0.5 * entry["held_out"]["before"]["rms_m"]
        assert 0.0 <= entry["held_out"]["excluded_share"] < 0.5
    assert d["all"]["held_out"]["after"]["rms_m"] < 0.06
    from PIL import Image
    with Image.open(fig) as im:
        assert im.size[0] > 800 and len(im.getcolors(1 << 20) or ()) > 50
    # replaying the session on the calibrated file applies the model, and says so
    code, _, err = run(capsys, ["replay", "--anchors", str(out), "--ranges", str(ranges), "--truth", str(truth),
                                "--out", str(tmp_path / "est.csv"), "--json", str(tmp_path / "r.json"),
                                "--no-plots", "--quiet"])
    assert code == 0, err
    assert "range bias: applying the model in" in err
    assert json.loads((tmp_path / "r.json").read_text())["range_bias"]["file"] == str(out)


def test_help(capsys) -> None:  # type: ignore[no-untyped-def]
    code, out, _ = run(capsys, ["calibrate", "bias", "--help"])
    assert code == 0 and out.startswith("usage: uwbloc calibrate bias") and "default: 67% of it" in out
    code, out, _ = run(capsys, ["calibrate", "--help"])
    assert code == 0 and "uwbloc calibrate bias" in out


def test_until_beyond_the_session_fits_it_all(capsys, files, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    anchors, ranges, truth = files
    code, stdout, err = run(capsys, ["calibrate", "bias", "--anchors", str(anchors), "--ranges", str(ranges),
                                     "--truth", str(truth), "--out", str(tmp_path / "a.yaml"), "--until-s", "99",
                                     "--json", "-"])
    assert code == 0, err
    assert "nothing held out" in stdout
    d = json.loads(stdout[stdout.index("{"):])
    assert d["all"]["held_out"] is None and not d["session"]["split_default"]


def test_bad_input_is_one_line(capsys, files, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    anchors, ranges, truth = files
    base = ["calibrate", "bias", "--anchors", str(anchors)]
    nocol = tmp_path / "nocol.csv"
    nocol.write_text("t_ms,anchor_id\n1,1\n")
    binary = tmp_path / "binary.csv"
    binary.write_bytes(b"t_ms,anchor_id,distance_m\n1,1,\xff\xfe\n")
    late = tmp_path / "late.csv"
    late.write_text("t_ms,x_m,y_m,z_m\n900000,1,1,1\n900100,1,1,1\n")
    few = tmp_path / "few.csv"  # anchor 5 keeps only its first readings
    lines = ranges.read_text().splitlines()
    kept = ([ln for ln in lines[1:] if ln.split(",")[1] != "5"]
            + [ln for ln in lines[1:] if ln.split(",")[1] == "5"][:10])
    few.write_text("\n".join([lines[0], *kept]) + "\n")
    out = str(tmp_path / "o.yaml")
    one_line_error(capsys, [*base, "--ranges", str(nocol), "--truth", str(truth), "--out", out],
                   "nocol.csv: header is 't_ms,anchor_id', expected 't_ms,anchor_id,distance_m'")
    one_line_error(capsys, [*base, "--ranges", str(binary), "--truth", str(truth), "--out", out],
                   "not UTF-8 text")
    one_line_error(capsys, [*base, "--ranges", str(ranges), "--truth", str(late), "--out", out], "no time overlap")
    one_line_error(capsys, [*base, "--ranges", str(few), "--truth", str(truth), "--out", out],
                   "too few good readings", "anchor 5 has")
    one_line_error(capsys, [*base, "--ranges", str(ranges), "--truth", str(truth), "--out", str(ranges)],
                   "is the input --ranges")
    one_line_error(capsys, [*base, "--ranges", str(ranges), "--truth", str(truth), "--out", out, "--json", out],
                   "are the same file")
    one_line_error(capsys, [*base, "--ranges", str(ranges), "--truth", str(truth), "--out", out, "--plot", "x.gif"],
                   "must end in .png")
    one_line_error(capsys, [*base, "--ranges", str(ranges), "--truth", str(truth), "--out", "/nonexistent/o.yaml"],
                   "no directory /nonexistent")
    one_line_error(capsys, [*base, "--ranges", str(ranges), "--truth", str(truth), "--out", out, "--until-s", "0"],
                   "--until-s must be > 0")
    one_line_error(capsys, ["calibrate", "bias", "--ranges", str(ranges)], "required: --anchors")
    code, stdout, err = run(capsys, [*base, "--ranges", str(ranges), "--truth", str(truth)])  # a report only
    assert code == 0 and "no --out: nothing written" in stdout and "held out" in stdout, err
    assert not Path(out).exists()                    # nothing written on a refusal


# -- the simulated arena, through the real commands -------------------------------------------


def _scenario(tmp_path: Path, name: str, spread: float, circle: bool) -> Path:
    from uwbloc.scenario import default_mapping

    m = default_mapping()
    m["hardware_seed"] = 11                          # the same devices in every flight
    m["duration_s"] = 20.0
    m["radio"]["antenna_delay_spread_ticks"] = spread
    if circle:
        m["trajectory"].update({"kind": "circle", "center": [2.8, 3.2, 1.4], "radius_m": 1.3, "speed_mps": 0.8})
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(m))
    return path


def _rmse(capsys, argv: list[str], tmp_path: Path) -> float:  # type: ignore[no-untyped-def]
    js = tmp_path / "m.json"
    code, _, err = run(capsys, [*argv, "--quiet", "--json", str(js)])
    assert code == 0, err
    return float(json.loads(js.read_text())["rmse_m"]["3d"])


def test_calibrated_on_one_flight_a_second_flies_as_the_ideal_room(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    rec = tmp_path / "rec1"
    code, _, err = run(capsys, ["sim", "--scenario", str(_scenario(tmp_path, "f1", 50.0, False)), "--out", str(rec),
                                "--quiet", "--no-plots"])
    assert code == 0, err
    cal = tmp_path / "A_cal.yaml"
    code, _, err = run(capsys, ["calibrate", "bias", "--anchors", str(rec / "anchors.yaml"), "--ranges",
                                str(rec / "ranges.csv"), "--truth", str(rec / "truth.csv"), "--out", str(cal)])
    assert code == 0, err
    other = str(_scenario(tmp_path, "f2", 50.0, True))
    raw = _rmse(capsys, ["sim", "--seed", "2", "--scenario", other], tmp_path)
    calibrated = _rmse(capsys, ["sim", "--seed", "2", "--scenario", other, "--anchors", str(cal)], tmp_path)
    ideal = _rmse(capsys, ["sim", "--seed", "2", "--scenario", str(_scenario(tmp_path, "f0", 0.0, True))], tmp_path)
    assert calibrated <= 1.3 * ideal, (calibrated, ideal)
    assert raw > 2 * calibrated, (raw, calibrated)


# -- without truth: the self-localization pairs ------------------------------------------------


def test_pair_offsets_are_shown_and_written_only_when_asked(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    base = ["calibrate", "--sim", "--scenario", str(ten_anchor_room(tmp_path)), "--seed", "3", "--quiet"]
    shown, js = tmp_path / "shown.yaml", tmp_path / "shown.json"
    code, out, err = run(capsys, [*base, "--out", str(shown), "--json", str(js)])
    assert code == 0, err
    assert "range bias from the pairs (per-anchor" in out and "not written: --write-bias" in out
    assert load_anchors(shown).range_bias is None                       # never applied silently
    d = json.loads(js.read_text())
    est = d["pair_bias"]["anchors"]
    assert not d["pair_bias"]["written"] and set(est) == {str(a) for a in range(1, 11)}
    assert all(0 < e["std_m"] < 0.05 for e in est.values())            # each with its standard error
    true = d["truth"]["offsets_true_m"]
    assert np.sqrt(np.mean([(est[a]["const_m"] - true[a]) ** 2 for a in true])) < 0.04
    written = tmp_path / "written.yaml"
    code, out, err = run(capsys, [*base, "--out", str(written), "--write-bias"])
    assert code == 0, err
    assert f"written into {written}" in out
    rb = load_anchors(written).range_bias
    assert rb is not None
    for a, e in est.items():
        assert rb.of(int(a)) == AnchorBias(const_m=round(e["const_m"], 5))
    one_line_error(capsys, [*base, "--write-bias"], "--write-bias writes into the anchors file: give --out")
    one_line_error(capsys, [*base, "--out", str(written), "--write-bias", "--host-config", str(tmp_path / "h.yaml")],
                   "would each subtract the same offsets")
    one_line_error(capsys, ["calibrate", "--sim", "--quiet", "--out", str(written), "--write-bias", "--delays", "off"],
                   "--write-bias: the pairs give no antenna-delay offsets")


def test_a_scenario_keeps_its_anchors_uncalibrated(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    from uwbloc.scenario import default_mapping

    m = default_mapping()
    m["anchors"][1]["range_bias"] = {"const_m": -0.2}
    sc = tmp_path / "s.yaml"
    sc.write_text(yaml.safe_dump(m))
    one_line_error(capsys, ["sim", "--scenario", str(sc)], "range_bias belongs in the host's anchors file")


def test_the_hardware_seed_keeps_the_devices_across_seeds() -> None:
    import dataclasses

    from uwbloc.scenario import load_scenario
    from uwbloc.sim.arena import Arena

    sc = load_scenario(None)
    radio = dataclasses.replace(sc.arena.radio, antenna_delay_spread_ticks=50.0)

    def devices(seed: int, hardware: int | None) -> list[tuple[float, float, float]]:
        arena = Arena(dataclasses.replace(sc.arena, radio=radio, seed=seed, hardware_seed=hardware))
        nodes = [*arena.anchors.values(), arena.crazyflie.node]
        return [(n.clock.drift_ppm, n.tx_delay_s, n.rx_delay_s) for n in nodes]

    assert devices(1, 7) == devices(2, 7)
    assert devices(1, None) != devices(2, None)
