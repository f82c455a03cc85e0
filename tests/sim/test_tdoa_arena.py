"""The simulated room in TDoA mode (scenario `mode: tdoa`): the anchors run the core's TDoA
anchor on the medium's delayed transmission, every Crazyflie the deck's tag node switched to
listening by its host's TdoaPipeline; the hosts poll side by side (sim/hosts.py)."""
from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import pytest
import yaml

from uwbloc.cli.main import main
from uwbloc.configfile import ConfigError
from uwbloc.core.tdoa_engines import TdoaTagEngine
from uwbloc.protocol import TagMode
from uwbloc.scenario import default_mapping, parse_scenario
from uwbloc.sim.clock import WRAP, DeviceClock
from uwbloc.sim_session import SimSession

from .test_multi_tag import TODAYS_KEYS


def tdoa_room(duration_s: float, tags: int, radio: str = "ideal", **radio_keys: Any) -> dict[str, Any]:
    """The shipped TDoA classroom cut to `tags` Crazyflies; by default in the ideal world (the
    ideal scenario's radios, the true anchors)."""
    data = copy.deepcopy(default_mapping("tdoa_classroom"))
    if radio == "ideal":
        ideal = default_mapping("ideal")
        data["radio"], data["setup"] = ideal["radio"], ideal["setup"]
    data["radio"].update(radio_keys)
    data["duration_s"] = duration_s
    data["tags"] = data["tags"][:tags]
    return data


def fly(data: dict[str, Any]) -> tuple[SimSession, dict[str, Any]]:
    session = SimSession(parse_scenario(data))
    return session, session.run()


def test_time_of_inverts_the_counter_across_the_wrap() -> None:
    clock = DeviceClock(WRAP - 1000, 20.0)  # wraps within the first nanoseconds
    for after, lead in ((0.0, 10_000_000), (0.5, 1), (17.3, 2**39 - 1)):
        target = (clock.ticks(after) + lead) % WRAP
        t = clock.time_of(target, after)
        assert t > after and clock.ticks(t) == target and clock.ticks(t - 1e-12) != target


def test_tdoa_maths_without_noise_past_the_40_bit_wrap() -> None:
    """Noise off, clocks +-20 ppm: the polled pair means are the true distance differences to a
    few millimetres, over the wrap of the anchors' counters. A medium that sent delayed frames
    at the wrong time (or stamped them wrongly) misses by metres."""
    data = tdoa_room(6.0, 1, range_noise_m=0.0, outlier_prob=0.0, loss_prob=0.0, clock_drift_ppm=20.0)
    data["seed"] = 3
    session, m = fly(data)
    wrapped = [a for a, node in session.arena.anchors.items()
               if node.clock.offset_ticks + 6.0 * 63.8976e9 * (1 + node.clock.drift_ppm * 1e-6) > WRAP]
    assert wrapped  # at least one anchor's counter wrapped during the flight
    t = m["tags"]["cf1"]
    pairs = t["tdoa"]["pair_error_m"]
    assert pairs["means"] > 1500 and pairs["rms"] < 0.005 and pairs["max_abs"] < 0.01
    assert t["rmse_m"]["3d"] < 0.02
    assert m["tdoa_anchors"]["late"] == 0 and m["tdoa_anchors"]["tx_errors"] == 0
    assert t["tdoa"]["listener"]["clock_outliers"] == 0


def test_late_delayed_transmissions_are_refused_as_the_driver_does() -> None:
    """A microcontroller slower than the slot leaves the anchors' delayed starts behind the
    radio's clock: the frames are refused (tx_start_at), counted late, never sent."""
    data = tdoa_room(1.0, 1, mcu_latency_us=950.0, mcu_jitter_us=0.0)
    session, m = fly(data)
    anchors = m["tdoa_anchors"]
    assert anchors["late"] > 100
    assert sum(node.frames_sent for node in session.arena.anchors.values()) == anchors["sent"]
    assert sum(int(node.state.tx_late) for node in session.arena.anchors.values()) == anchors["late"]


def test_ten_hosts_poll_side_by_side_each_at_the_full_rate() -> None:
    """Ten listening Crazyflies, each polled every 15 ms over its own link: every one gets its
    updates (ten hosts queueing in one loop would not fit their round trips into 15 ms)."""
    session, m = fly(tdoa_room(1.2, 10, loss_prob=0.0))
    assert set(m["tags"]) == {f"cf{i}" for i in range(1, 11)}
    for name, t in m["tags"].items():
        assert all(k in t for k in TODAYS_KEYS), name
        assert t["update_rate_hz"] >= 60 and t["fresh_update_rate_hz"] >= 55, name  # 1.2 s: the start counts
        assert t["tdoa"]["tdoa_per_s"] > 900 and t["rmse_m"]["3d"] < 0.15, name
    assert all(cf.tag_node is not None and cf.tag_node.mode == TagMode.TDOA for cf in session.arena.crazyflies)
    assert m["frames"]["collisions"] == 0 and m["tdoa_anchors"]["late"] == 0
    assert m["airtime"]["per_second"] and 0.2 < m["airtime"]["overall"] < 0.35  # 8 x 91-byte packets per ms


def test_a_tdoa_room_is_reproducible() -> None:
    data = tdoa_room(1.5, 2)
    a, b = fly(data)[1], fly(data)[1]
    for name in ("cf1", "cf2"):
        assert a["tags"][name]["rmse_m"] == b["tags"][name]["rmse_m"]
        assert a["tags"][name]["tdoa"]["listener"] == b["tags"][name]["tdoa"]["listener"]


def test_the_realistic_channel_reaches_the_tdoa_packets() -> None:
    """Antenna delays, patterns, NLOS and heavy-tailed noise: the pairs the host gets are off by
    decimetres (per-anchor delays do not cancel in a TDoA), frames are lost, the listener still
    measures and the host still flies."""
    session, m = fly(tdoa_room(3.0, 1, radio="realistic"))
    t = m["tags"]["cf1"]
    assert 0.05 < t["tdoa"]["pair_error_m"]["rms"] < 1.0
    listener = t["tdoa"]["listener"]
    assert listener["frames"] < 0.97 * m["tdoa_anchors"]["sent"]  # 5 % of frames lost
    assert t["update_rate_hz"] >= 60 and t["rmse_m"]["3d"] < 0.5
    assert set(listener) == set(TdoaTagEngine.COUNTERS)


def test_mode_and_cycle_are_checked() -> None:
    base = tdoa_room(1.0, 1)
    for key, value, words in (("mode", "tdma", "not one of"), ("tdoa", {"slot_us": 100}, "slot_us"),
                              ("tdoa", {"slot_count": 4}, "slot_count"), ("tdoa", {"slot_us": 2500}, "cycle")):
        data = dict(base, **{key: value})
        with pytest.raises(ConfigError, match=words):
            parse_scenario(data)
    assert parse_scenario(dict(base, tdoa={"slot_us": 500, "slot_count": 10})).arena.tdoa.slot_count == 10
    assert parse_scenario({k: v for k, v in base.items() if k != "mode"}).arena.mode == "twr"


def test_sim_command_flies_a_tdoa_room_and_reports_each_crazyflie(tmp_path: Path,
                                                                  capsys: pytest.CaptureFixture[str]) -> None:
    scenario = tmp_path / "room.yaml"
    scenario.write_text(yaml.safe_dump(tdoa_room(1.5, 3)))
    out = tmp_path / "m.json"
    assert main(["sim", "--scenario", str(scenario), "--serve-udp", "0"]) == 2  # cflib's side is TWR only
    assert "mode: tdoa" in capsys.readouterr().err
    rec = tmp_path / "rec"
    assert main(["sim", "--scenario", str(scenario), "--quiet", "--json", str(out), "--out", str(rec)]) == 0
    text = capsys.readouterr().out
    assert "TDoA/s" in text and "TDoA anchors" in text
    m = json.loads(out.read_text())
    assert m["mode"] == "tdoa" and set(m["tags"]) == {"cf1", "cf2", "cf3"}
    assert all(m["tags"][n]["mode"] == "tdoa" for n in m["tags"])
    assert len(m["airtime"]["per_second"]) == 1
    rows = (tmp_path / "rec" / "cf2" / "tdoa.csv").read_text().splitlines()
    assert rows[0] == "t_ms,anchor_a,anchor_b,tdoa_m" and len(rows) > 100
    # the recording replays through `uwbloc replay --tdoa`
    assert main(["replay", "--anchors", str(tmp_path / "rec" / "cf2" / "anchors.yaml"), "--tdoa",
                 str(tmp_path / "rec" / "cf2" / "tdoa.csv"), "--out", str(tmp_path / "est.csv")]) == 0


def test_an_anchor_switched_off_and_on_again() -> None:
    """Anchor 3 is off for a second: its slot stays empty, the tag bridges it (pairs 2-4), and
    after its firmware restarts it broadcasts in its slot again."""
    data = tdoa_room(3.0, 1)
    data["radio"]["anchor_failures"] = [{"id": 3, "from_s": 1.0, "to_s": 2.0}]
    session, m = fly(data)
    t = m["tags"]["cf1"]
    pairs = t["tdoa"]["pairs_per_s"]
    assert "2-4" in pairs and "2-3" in pairs and "3-4" in pairs
    assert t["update_rate_hz"] >= 60 and t["rmse_m"]["3d"] < 0.15
    sent = session.arena.tdoa_anchors[3].counters["sent"]
    assert 0.3 * 1000 * 3.0 / 8 < sent < 0.75 * 1000 * 3.0 / 8  # off a third of the flight, then back
    assert m["frames"]["collisions"] <= 2 and m["tdoa_anchors"]["late"] == 0
