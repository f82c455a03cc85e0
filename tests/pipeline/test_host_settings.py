"""The `host:` section: every key reachable from a file, documented, and acted on."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
import yaml

from uwbloc.configfile import ConfigError
from uwbloc.estimate.types import CORRECTED
from uwbloc.host_settings import describe_host, load_host_config, parse_host
from uwbloc.pipeline.runner import HostSettings
from uwbloc.protocol import AppConfig, AppPoll, PollKind, decode_app
from uwbloc.scenario import load_scenario
from uwbloc.sim_session import SimSession


def test_the_decks_eq_5_2_settings_come_from_a_config_file(tmp_path: Path) -> None:
    path = tmp_path / "host.yaml"
    path.write_text("host:\n  onboard_threshold_mm: 150\n  onboard_rho_permille: 300\n  method: seed\n")
    s = load_host_config(path)
    assert (s.onboard_threshold_mm, s.onboard_rho_permille, s.localizer.method) == (150, 300, "seed")
    assert parse_host({}).onboard_threshold_mm is None  # by default the deck keeps its own


@pytest.mark.parametrize("mapping, key", [
    ({"onboard_threshold_mm": 70000}, "host.onboard_threshold_mm"),
    ({"onboard_rho_permille": 1001}, "host.onboard_rho_permille"),
    ({"onboard_rho_permille": 0.5}, "host.onboard_rho_permille"),
    ({"poll_period_ms": 0}, "host.poll_period_ms"),
    ({"attitude": {"invert": True}}, "host.attitude.invert"),
])
def test_bad_host_keys_are_named(mapping: dict[str, object], key: str) -> None:
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        parse_host(mapping)


def test_print_host_config_documents_every_key_and_parses_back() -> None:
    text = describe_host()
    for key in ("poll_period_ms", "request_timeout_ms", "onboard_threshold_mm", "onboard_rho_permille",
                "invert_pitch", "yaw_offset_deg", "method", "ekf:"):
        assert key in text, key
    assert parse_host(yaml.safe_load(text)["host"]) == HostSettings()


def test_the_deck_is_configured_with_them() -> None:
    sc = load_scenario(None)
    host = dataclasses.replace(sc.host, onboard_threshold_mm=100, onboard_rho_permille=200)
    radio = dataclasses.replace(sc.arena.radio, outlier_prob=0.2)
    sc = dataclasses.replace(sc, duration_s=2.0, host=host, arena=dataclasses.replace(sc.arena, radio=radio))
    session = SimSession(sc)
    corrected = []
    session.pipeline.on_batch(lambda r: corrected.append(bool(r.batch.onboard_correction)
                                                        and bool((r.batch.flags & CORRECTED).any())))
    session.run()
    reply = session.arena.crazyflie.engine.handle_app(AppPoll(what=PollKind.CONFIG, page=0).encode(), 0)
    config = decode_app(reply)
    assert isinstance(config, AppConfig) and (config.threshold_mm, config.rho_permille) == (100, 200)
    assert any(corrected)  # the deck limited jumps, and the host knows it did
