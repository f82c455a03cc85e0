"""`uwbloc run --mode tdoa` as a user runs it against a Crazyflie: cflib over udp:// (loopback) to
a served deck running the firmware's own tag node (tag_node.c), which the host switches to TDoA
with its app_config_set and whose TDoA pages it polls. The deck's listener is fed the time
differences a hovering Crazyflie measures (ring pairs of eight anchors, 0.5 ms slots, 15 cm of
noise per TDoA); the poses must find it. Bad combinations of arguments: one line, exit code 2."""
from __future__ import annotations

import csv
import json
import math
import random
from pathlib import Path

import pytest

from uwbloc.anchors import save_anchors
from uwbloc.core.engines import NullRadio, RadioEvent, TagSettings
from uwbloc.core.tdoa_engines import TagNode, TdoaTagSettings
from uwbloc.protocol import ADDR_TAG_BASE, PAN_ID, TagMode
from uwbloc.sim.crtp_plugin import CrtpPlugin
from uwbloc.sim.crtp_server import CrtpUdpServer

from ..estimate.tdoa_synth import room8
from .test_cli import one_line_error, uwbloc

HOVER = (2.5, 3.2, 1.1)
SLOT_S, TDOA_STD_M = 0.0005, 0.15


class ListeningDeck:
    """The deck in a room of TDoA anchors: every 0.5 ms the next anchor of the ring sends, and
    (in TDoA mode) the listener gets its pair with the anchor before it."""

    def __init__(self) -> None:
        self.node = TagNode(NullRadio(), TagSettings(pan_id=PAN_ID, address=ADDR_TAG_BASE + 1),
                            TdoaTagSettings(pan_id=PAN_ID))
        self.node.on_event(RadioEvent.INIT, 0)
        anchors = room8()
        self.ids = sorted(anchors.ids)
        self.dist = {a: math.dist(HOVER, anchors.position(a)) for a in self.ids}
        self.rng = random.Random(3)
        self.k = 0
        self.t_s: float | None = None

    def handler(self, request: bytes, now_s: float) -> bytes:
        if self.t_s is None:
            self.t_s = now_s
        while self.t_s + SLOT_S <= now_s:  # the packets since the last request
            self.t_s += SLOT_S
            self.k += 1
            if self.node.mode == TagMode.TDOA:
                prev, cur = self.ids[(self.k - 1) % len(self.ids)], self.ids[self.k % len(self.ids)]
                a, b = min(prev, cur), max(prev, cur)
                um = round((self.dist[b] - self.dist[a] + self.rng.gauss(0.0, TDOA_STD_M)) * 1e6)
                self.node.tdoa_add(a, b, um, round(self.t_s * 1e6))
        return self.node.handle_app(request, round(now_s * 1e6))


@pytest.fixture
def room(tmp_path: Path):  # type: ignore[no-untyped-def]
    save_anchors(tmp_path / "anchors.yaml", room8())
    deck = ListeningDeck()
    with CrtpUdpServer(CrtpPlugin(deck.handler).handler, port=0) as server:
        yield tmp_path, deck, server.uri


def test_run_mode_tdoa_switches_the_deck_and_finds_the_crazyflie(room) -> None:  # type: ignore[no-untyped-def]
    d, deck, uri = room
    r = uwbloc("run", "--uri", uri, "--mode", "tdoa", "--anchors", str(d / "anchors.yaml"), "--duration", "3",
               "--quiet", "--poses", str(d / "poses.csv"), "--json", str(d / "m.json"))
    assert r.returncode == 0, r.stderr
    assert deck.node.mode == TagMode.TDOA and deck.node.ctx.count.mode_changes == 1
    m = json.loads((d / "m.json").read_text())
    rows = list(csv.DictReader((d / "poses.csv").open()))
    settled = rows[len(rows) // 3:]
    errors = [math.dist(HOVER, (float(p["x_m"]), float(p["y_m"]), float(p["z_m"]))) for p in settled]
    rms = math.sqrt(sum(e * e for e in errors) / len(errors))
    print(f"\nrun --mode tdoa over udp://: {m['poses']} poses, {m['update_rate_hz']:.1f}/s, "
          f"rms {rms * 100:.1f} cm from the hover point after the first second")
    assert m["mode"] == "tdoa" and "slots" not in m
    assert m["update_rate_hz"] > 50 and len(rows) > 100
    assert rms < 0.05


def test_run_mode_twr_puts_a_listening_deck_back_to_ranging(room) -> None:  # type: ignore[no-untyped-def]
    d, deck, uri = room
    deck.node.handle_app(_config_set(TagMode.TDOA), 0)
    r = uwbloc("run", "--uri", uri, "--anchors", str(d / "anchors.yaml"), "--duration", "0.5", "--quiet")
    assert r.returncode == 0, r.stderr
    assert deck.node.mode == TagMode.TWR


def _config_set(mode: TagMode) -> bytes:
    from uwbloc.protocol import PROTO_VERSION, AppConfigSet
    return AppConfigSet(anchor_count=1, anchor_ids=(1,) + (0,) * 15, rho_permille=1000, proto_version=PROTO_VERSION,
                        mode=mode).encode()


def test_a_deck_that_only_ranges_refuses_tdoa_in_one_line() -> None:
    """The in-process simulated Crazyflie runs the TWR tag alone (no TDoA arena yet)."""
    r = uwbloc("run", "--uri", "sim://", "--mode", "tdoa", "--duration", "1", "--quiet")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "refused mode tdoa" in r.stderr


def test_run_refuses_arguments_of_the_other_mode(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    base = ["run", "--uri", "udp://127.0.0.1:1", "--anchors", str(tmp_path / "a.yaml")]
    one_line_error(capsys, base + ["--mode", "tdoa", "--slots", "4"], "--slots", "--mode tdoa")
    one_line_error(capsys, base + ["--mode", "tdoa", "--out", str(tmp_path / "rec")], "--out", "--poses")
    one_line_error(capsys, base + ["--start", "1", "2", "0"], "--start", "--mode tdoa")
    one_line_error(capsys, base + ["--mode", "tdoa", "--start", "1", "nan", "0"], "--start", "not finite")
    one_line_error(capsys, base + ["--mode", "tdma"], "--mode", "invalid choice")
