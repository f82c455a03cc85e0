"""The range-bias model: its values, its place in the anchors file (which cfclient must still
read), and the localizer's hook that subtracts it."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from uwbloc.anchors import AnchorFileError, AnchorSet, load_anchors, parse_anchors, save_anchors
from uwbloc.bench.synthetic import SimConfig, room_anchors, run, simulate
from uwbloc.calibrate.frame import mirrored, shifted
from uwbloc.estimate.config import LocalizerConfig
from uwbloc.estimate.localizer import Localizer, debias
from uwbloc.estimate.types import RangeBatch
from uwbloc.metrics import ErrorStats
from uwbloc.range_bias import AnchorBias, RangeBiasModel

ROOM = {1: (0.0, 0.0, 0.2), 2: (6.0, 0.0, 2.8), 3: (6.0, 6.0, 0.2), 4: (0.0, 6.0, 2.8)}


def model(terms: dict[int, AnchorBias], anchors: dict[int, tuple[float, float, float]] = ROOM) -> RangeBiasModel:
    return RangeBiasModel.from_terms(terms, anchors)


def test_values_against_the_formula() -> None:
    b = AnchorBias(const_m=-0.2, sin_el_m=0.1, sin2_el_m=0.05, cos_el_cos_az_m=0.03, cos_el_sin_az_m=-0.04,
                   range_scale=0.01)
    m = model({1: b})
    tag = np.array([3.0, 2.0, 1.4])
    v = tag - np.array(ROOM[1])
    el, az, d = math.atan2(v[2], math.hypot(v[0], v[1])), math.atan2(v[1], v[0]), float(np.linalg.norm(v))
    expected = (-0.2 + 0.1 * math.sin(el) + 0.05 * math.sin(el) ** 2 + 0.03 * math.cos(el) * math.cos(az)
                - 0.04 * math.cos(el) * math.sin(az) + 0.01 * d)
    got = m.bias_m([1, 2, 9], tag)
    assert got[0] == pytest.approx(expected, abs=1e-12)
    assert got[1] == 0.0 and got[2] == 0.0          # anchors without terms, or unknown: no bias
    np.testing.assert_allclose(m.bias_m([1, 2], None), [-0.2, 0.0])       # no position yet: the constant
    np.testing.assert_allclose(m.bias_m([1], np.full(3, np.nan)), [-0.2])
    many = np.array([tag, tag + 0.5])                 # one position per reading, vectorized
    assert m.bias_m([1, 1], many)[0] == pytest.approx(expected)


def test_elevations_and_distances_outside_the_fit_are_clamped() -> None:
    m = model({1: AnchorBias(const_m=0.0, sin_el_m=1.0, elevation_deg=(0.0, 30.0), range_scale=0.1,
                             distance_m=(1.0, 2.0))})
    above = np.array([0.0, 0.1, 5.2])                 # almost straight above anchor 1: el ~ 89 deg, d = 5 m
    assert m.bias_m([1], above)[0] == pytest.approx(math.sin(math.radians(30.0)) + 0.1 * 2.0)


def test_debias_keeps_missing_values_and_drops_impossible_ones() -> None:
    m = model({1: AnchorBias(const_m=-0.3), 2: AnchorBias(const_m=2.0)})
    batch = RangeBatch(0.0, np.array([1, 2, 3]), np.array([0.0, 1.5, 2.0]), np.array([0, 1, 1]),
                       np.zeros(3), False)
    out = debias(m, batch, None)
    assert out.distances_m[0] == 0.0 and math.isnan(out.distances_m[1]) and out.distances_m[2] == 2.0
    assert batch.distances_m[1] == 1.5              # the caller's batch is not changed
    out = debias(m, RangeBatch(0.0, np.array([1]), np.array([4.0]), np.array([1]), np.zeros(1), False), None)
    assert out.distances_m[0] == pytest.approx(4.3)


def test_the_anchors_file_carries_it_and_cfclient_still_reads_it(tmp_path: Path) -> None:
    anchors = AnchorSet.from_mapping(ROOM)
    terms = {1: AnchorBias(const_m=-0.21, sin_el_m=0.04, elevation_deg=(-5.0, 40.0)), 3: AnchorBias(const_m=0.1)}
    with_bias = AnchorSet(anchors.ids, anchors.positions, model(terms))
    path = tmp_path / "a.yaml"
    save_anchors(path, with_bias, "a header\nof two lines")
    back = load_anchors(path)
    assert back == with_bias and back.range_bias == with_bias.range_bias
    # cfclient's LPS tab: yaml.safe_load, then (pos['x'], pos['y'], pos['z']) for every top-level key
    data = yaml.safe_load(path.read_text())
    assert {i: (p["x"], p["y"], p["z"]) for i, p in data.items()} == ROOM
    assert path.read_text().startswith("# a header\n# of two lines\n")
    plain = tmp_path / "plain.yaml"
    save_anchors(plain, anchors)
    assert "range_bias" not in plain.read_text() and load_anchors(plain).range_bias is None


@pytest.mark.parametrize("bias, needle", [
    ({"const": 0.1}, "unknown key 'const'"),
    ({"const_m": "x"}, "const_m: 'x' is not a finite number"),
    ({"const_m": 7.0}, "not a plausible range bias"),
    ({"sin_el_m": 0.1, "elevation_deg": [40, 10]}, "elevation_deg: [40.0, 10.0] is not an interval"),
    ([0.1], "expected a mapping of terms"),
])
def test_bad_range_bias_keys_are_named(bias: object, needle: str) -> None:
    m = {a: {"x": p[0], "y": p[1], "z": p[2]} for a, p in ROOM.items()}
    m[2]["range_bias"] = bias  # type: ignore[assignment]
    with pytest.raises(AnchorFileError) as e:
        parse_anchors(m, "f.yaml")
    assert str(e.value).startswith("f.yaml: anchor 2.range_bias") and needle in str(e.value)


def test_moving_and_mirroring_the_anchors_keep_the_model() -> None:
    terms = {1: AnchorBias(const_m=-0.2, sin_el_m=0.1, elevation_deg=(-10.0, 50.0))}
    a = AnchorSet(AnchorSet.from_mapping(ROOM).ids, AnchorSet.from_mapping(ROOM).positions, model(terms))
    moved = shifted(a, (1.0, 2.0, 0.5))
    tag = np.array([3.0, 3.0, 1.0])
    assert moved.range_bias is not None and a.range_bias is not None
    assert moved.range_bias.bias_m([1], tag + (1.0, 2.0, 0.5))[0] == pytest.approx(a.range_bias.bias_m([1], tag)[0])
    flipped = mirrored(a)
    assert flipped.range_bias is not None
    assert flipped.range_bias.bias_m([1], tag * (1, 1, -1))[0] == pytest.approx(a.range_bias.bias_m([1], tag)[0])
    assert flipped.range_bias.of(1) == AnchorBias(const_m=-0.2, sin_el_m=-0.1, elevation_deg=(-50.0, 10.0))


def test_a_model_must_sit_on_the_anchors_it_names() -> None:
    base = AnchorSet.from_mapping(ROOM)
    with pytest.raises(ValueError, match="range-bias model"):
        AnchorSet(base.ids, base.positions, model({1: AnchorBias(const_m=0.1)}, {1: (9.0, 9.0, 9.0)}))


def _biased_flight(bias: RangeBiasModel, cfg: SimConfig):
    """A synthetic flight whose every reading carries `bias` at the tag's true position."""
    flight = simulate(cfg)
    for b in flight.batches:
        tags = flight.truth_at(np.asarray(b.measured_t))
        b.distances_m = np.where(b.distances_m > 0, b.distances_m + bias.bias_m(b.anchor_ids, tags), 0.0)
    return flight


def test_the_localizer_subtracts_the_model_seen_from_its_last_estimate() -> None:
    anchors = room_anchors()
    rng = np.random.default_rng(4)
    terms = {a: AnchorBias(const_m=float(rng.uniform(-0.4, -0.15)), sin_el_m=float(rng.uniform(-0.15, 0.15)),
                           cos_el_cos_az_m=float(rng.uniform(-0.15, 0.15))) for a in anchors.ids}
    bias = RangeBiasModel.from_terms(terms, dict(zip(anchors.ids, anchors.positions)))
    cfg = SimConfig(duration_s=15.0)
    host = LocalizerConfig.from_mapping({"ekf": {"estimate_offset": False}})

    def rmse(anchor_set: AnchorSet, flight) -> float:
        est, tru, _ = run(Localizer(host, anchor_set), flight)
        return ErrorStats.from_arrays(est, tru).rmse_3d

    ideal = rmse(anchors, simulate(cfg))
    biased = _biased_flight(bias, cfg)
    raw = rmse(anchors, biased)
    calibrated = rmse(AnchorSet(anchors.ids, anchors.positions, bias), biased)
    assert raw > 4 * ideal                      # 15-40 cm short, +-15 cm with the angles
    assert calibrated < 1.15 * ideal, (calibrated, ideal)
