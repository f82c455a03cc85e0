"""LocalizerConfig.from_mapping: full key paths in errors, documented defaults that parse back."""
from __future__ import annotations

import dataclasses

import pytest
import yaml

from uwbloc.estimate.config import ConfigError, LocalizerConfig, describe


def test_defaults_and_describe_round_trip() -> None:
    text = describe()
    parsed = yaml.safe_load(text)
    assert list(parsed) == ["host"]
    assert LocalizerConfig.from_mapping(parsed["host"]) == LocalizerConfig()
    cfg = LocalizerConfig.from_mapping({"method": "seed", "ekf": {"model": "ca"}, "anchor_offsets_m": {3: 0.12}})
    assert LocalizerConfig.from_mapping(cfg.to_mapping()) == cfg
    assert LocalizerConfig.from_mapping(None) == LocalizerConfig()


def test_anchor_ids_0_and_255_are_ordinary_keys() -> None:
    cfg = LocalizerConfig.from_mapping({"anchor_range_std_m": {0: 0.08, 255: 0.2},
                                        "anchor_offsets_m": {0: -0.1, 255: 0.05},
                                        "zfix": {"enabled": True, "anchor": 0}})
    assert cfg.std_of(0) == 0.08 and cfg.std_of(255) == 0.2 and cfg.zfix.anchor == 0
    assert cfg.anchor_offsets_m == {0: -0.1, 255: 0.05}
    assert LocalizerConfig.from_mapping(cfg.to_mapping()) == cfg


def test_every_key_is_documented() -> None:
    text = describe()
    cfg = LocalizerConfig()
    sections = [cfg] + [getattr(cfg, f.name) for f in dataclasses.fields(cfg)
                        if dataclasses.is_dataclass(getattr(cfg, f.name))]
    assert len(sections) == 9
    for obj in sections:
        for f in dataclasses.fields(obj):
            assert f"{f.name}:" in text, f.name
            if not dataclasses.is_dataclass(getattr(obj, f.name)):
                assert f.metadata["doc"] and f.metadata["doc"] in text, f.name


@pytest.mark.parametrize(
    ("mapping", "message"),
    [
        ({"distance_filter": {"w": 0}}, r"^host\.distance_filter\.w: must be > 0$"),
        ({"distance_filter": {"w": -1e-3}}, r"^host\.distance_filter\.w: must be > 0$"),
        ({"distance_filter": {"v": "big"}}, r"^host\.distance_filter\.v: 'big' is not a number$"),
        ({"methd": "ekf"}, r"^host\.methd: unknown key \(known: method, "),
        ({"ekf": {"gate": 3}}, r"^host\.ekf\.gate: unknown key"),
        ({"method": "kalman"}, r"^host\.method: 'kalman' is not one of ekf, solver, seed$"),
        ({"correction": {"enabled": "yes"}}, r"^host\.correction\.enabled: 'yes' is not one of"),
        ({"correction": {"rho": 1.5}}, r"^host\.correction\.rho: must be in \[0, 1\]$"),
        ({"solve_z": 1}, r"^host\.solve_z: 1 is not true or false$"),
        ({"solver": {"max_iterations": 2.5}}, r"^host\.solver\.max_iterations: 2\.5 is not an integer$"),
        ({"solver": {"max_iterations": 0}}, r"^host\.solver\.max_iterations: must be in \[1, 100\]$"),
        ({"solver": {"start_m": [5, 5]}}, r"^host\.solver\.start_m: expected a list of 3 numbers$"),
        ({"solver": {"start_m": [5, 5, "x"]}}, r"^host\.solver\.start_m\[2\]: 'x' is not a number$"),
        ({"range_std_m": float("nan")}, r"^host\.range_std_m: nan is not finite$"),
        ({"zfix": {"enabled": True}}, r"^host\.zfix\.anchor: required when zfix\.enabled is true$"),
        ({"zfix": {"anchor": 256}}, r"^host\.zfix\.anchor: anchor id 256 is outside 0-255$"),
        ({"zfix": {"side": "under"}}, r"^host\.zfix\.side: 'under' is not one of below, above$"),
        ({"anchor_offsets_m": {3: 9.0}}, r"^host\.anchor_offsets_m\.3: 9 m is not a plausible range offset"),
        ({"anchor_offsets_m": {"three": 0.1}}, r"^host\.anchor_offsets_m\.three: 'three' is not an integer$"),
        ({"anchor_range_std_m": {-1: 0.1}}, r"^host\.anchor_range_std_m\.-1: anchor id -1 is outside 0-255$"),
        ({"anchor_range_std_m": {2: 0.0}}, r"^host\.anchor_range_std_m\.2: must be > 0$"),
        ({"monitor": {"failure_share": 0}}, r"^host\.monitor\.failure_share: must be in \(0, 1\]$"),
        ({"ekf": 3}, r"^host\.ekf: expected a mapping, got int$"),
        ([1, 2], r"^host: expected a mapping, got list$"),
    ],
)
def test_bad_values_name_the_key(mapping: object, message: str) -> None:
    with pytest.raises(ConfigError, match=message) as info:
        LocalizerConfig.from_mapping(mapping)  # type: ignore[arg-type]
    assert "\n" not in str(info.value)


def test_where_prefix_and_yaml_exponent() -> None:
    with pytest.raises(ConfigError, match=r"^scenario\.host\.ekf\.accel_noise: must be > 0$"):
        LocalizerConfig.from_mapping({"ekf": {"accel_noise": 0}}, where="scenario.host")
    # PyYAML reads 1e-3 (no dot) as a string; accepted as the number it means
    cfg = LocalizerConfig.from_mapping(yaml.safe_load("distance_filter: {w: 1e-3}"))
    assert cfg.distance_filter.w == 1e-3


def test_auto_resolution_per_method() -> None:
    seed = LocalizerConfig.from_mapping({"method": "seed"})
    s = seed.resolved_solver()
    assert (s.residual, s.loss, s.init) == ("squared", "linear", "seed")
    assert seed.correction_on() and seed.position_model() == "static"
    ekf = LocalizerConfig()
    s = ekf.resolved_solver()
    assert (s.residual, s.loss, s.init) == ("range", "huber", "linear")
    assert not ekf.correction_on() and ekf.position_model() == "cv"
    forced = LocalizerConfig.from_mapping({"correction": {"enabled": True}, "solver": {"residual": "squared"}})
    assert forced.correction_on() and forced.resolved_solver().residual == "squared"
