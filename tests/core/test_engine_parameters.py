"""One table of engine parameters (protocol/uwbloc.yaml `parameters`): the deck app, the anchor
image, the base station, the simulator and replay all run with it. The C defaults functions are
checked against the generated table, the engines the simulator and replay really run (their C
structs) against the C defaults, and the firmware sources for taking their settings from the
defaults functions rather than from numbers of their own."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from uwbloc._core import ffi, lib
from uwbloc.protocol import ADDR_BASE_STATION, PARAMETERS, anchor_address, tag_address
from uwbloc.recording import RangeLog
from uwbloc.replay import ReplayTransport
from uwbloc.scenario import load_scenario
from uwbloc.sim.arena import Arena
from uwbloc.sim.base_station import SimBaseStation

ROOT = Path(__file__).resolve().parents[2]
FIRMWARE = ROOT / "firmware"


def _c_tag() -> dict[str, int]:
    c = ffi.new("struct tag_config *")
    lib.tag_config_default(c, 7)
    assert c.twr.address == tag_address(7) and c.twr.antenna_delay_ticks == 0
    return {"reply_timeout_us": c.twr.reply_timeout_us, "ranging_gap_us": c.ranging_gap_us,
            "stale_us": c.table.stale_us, "anchors": list(c.anchor_ids)[:c.anchor_count]}


def _c_localize(c: object) -> dict[str, int]:
    t = c.timing  # type: ignore[attr-defined]
    return {"reply_timeout_us": c.twr.reply_timeout_us, "ranging_gap_us": t.ranging_gap_us,  # type: ignore[attr-defined]
            "ack_timeout_us": t.ack_timeout_us, "token_tries": t.token_tries,
            "attempts_per_ranging": t.attempts_per_ranging}


def _running_tag(engine: object) -> dict[str, int]:
    ctx = engine.ctx  # type: ignore[attr-defined]
    return {"reply_timeout_us": ctx.twr.cfg.reply_timeout_us, "ranging_gap_us": ctx.ranging_gap_us,
            "stale_us": ctx.table.cfg.stale_us}


def _running_localize(le: object) -> dict[str, int]:
    c = le.cfg  # type: ignore[attr-defined]
    return {"reply_timeout_us": le.twr.cfg.reply_timeout_us, "ranging_gap_us": c.ranging_gap_us,  # type: ignore[attr-defined]
            "ack_timeout_us": c.ack_timeout_us, "token_tries": c.token_tries,
            "attempts_per_ranging": c.attempts_per_ranging}


def test_the_c_defaults_are_the_table() -> None:
    p = PARAMETERS
    tag = _c_tag()
    assert tag == {"reply_timeout_us": p["TAG_REPLY_TIMEOUT_US"], "ranging_gap_us": p["TAG_RANGING_GAP_US"],
                   "stale_us": p["TAG_STALE_US"], "anchors": list(range(p["TAG_DEFAULT_ANCHORS"]))}
    a = ffi.new("struct anchor_config *")
    lib.anchor_config_default(a, 0)
    assert a.final_timeout_us == p["ANCHOR_FINAL_TIMEOUT_US"] and a.localize.twr.address == anchor_address(0)
    localize = {"reply_timeout_us": p["LOCALIZE_REPLY_TIMEOUT_US"], "ranging_gap_us": p["LOCALIZE_RANGING_GAP_US"],
                "ack_timeout_us": p["LOCALIZE_ACK_TIMEOUT_US"], "token_tries": p["LOCALIZE_TOKEN_TRIES"],
                "attempts_per_ranging": p["LOCALIZE_ATTEMPTS_PER_RANGING"]}
    assert _c_localize(a.localize) == localize
    b = ffi.new("struct base_bridge_config *")
    lib.base_bridge_config_default(b)
    assert b.silence_margin_us == p["BASE_SILENCE_MARGIN_US"] and b.token.twr.address == ADDR_BASE_STATION
    assert _c_localize(b.token) == localize
    for name, value in p.items():  # and the C macros are the generated Python values
        assert getattr(lib, f"PROTO_PARAM_{name}") == value, name


def test_the_simulator_and_replay_run_the_deck_anchor_and_base_settings() -> None:
    """Before the table: the simulated deck waited 1000 us for a reply (the deck 2000), ranged
    every 300 us (500) with a 300 ms stale time (500 ms), its anchors waited 2000 us for a FINAL
    (the board 5000 us)."""
    deck = _c_tag()
    del deck["anchors"]
    arena = Arena(load_scenario(None).arena)
    assert _running_tag(arena.crazyflie.engine) == deck
    a = ffi.new("struct anchor_config *")
    lib.anchor_config_default(a, 0)
    for engine in arena.anchor_engines.values():
        assert engine.ctx.final_timeout_us == a.final_timeout_us
        # the simulator subtracts the nominal antenna delays in software, the board's radio does
        assert _running_localize(engine.ctx.localize) == _c_localize(a.localize)
    base = SimBaseStation(arena, lambda data: None)
    b = ffi.new("struct base_bridge_config *")
    lib.base_bridge_config_default(b)
    assert base.bridge.ctx.silence_margin_us == b.silence_margin_us
    assert _running_localize(base.bridge.ctx.token) == _c_localize(b.token)
    log = RangeLog(np.array([0.0, 0.1]), np.array([0, 1]), np.array([1000, 2000]))
    assert _running_tag(ReplayTransport(log, (0, 1)).deck) == deck


def _source(path: Path) -> str:
    return re.sub(r"/\*.*?\*/", "", path.read_text(), flags=re.S)  # code, not comments


def test_the_firmware_images_take_their_settings_from_the_defaults() -> None:
    deck = _source(FIRMWARE / "crazyflie_deck" / "src" / "uwbloc_deck.c")
    assert re.search(r"\btag_config_default\(&tcfg,", deck)
    anchor = _source(FIRMWARE / "anchor" / "src" / "main.c")
    assert re.search(r"\banchor_config_default\(&acfg, app\.id\)", anchor)
    base = _source(FIRMWARE / "anchor" / "src" / "base_station.c")
    assert re.search(r"\bbase_bridge_config_default\(&cfg\)", base)
    for name, text in (("deck", deck), ("anchor", anchor), ("base", base)):
        for key in ("reply_timeout_us", "ranging_gap_us", "stale_us", "final_timeout_us", "ack_timeout_us",
                    "token_tries", "attempts_per_ranging", "silence_margin_us"):
            assert not re.search(rf"\.{key}\s*=", text), f"{name} sets {key} itself"
        assert not re.search(r"#define \w*(TIMEOUT|GAP|STALE)\w*_US", text), name
