"""Data safety in calibrate: it refuses distances no room can have, ends when the base
station never does, and no longer loses a whole sequence to a lost token acknowledgement."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import yaml

from uwbloc.protocol import (LocalizeEnd, SerialLocalizeDone, SerialStartLocalize, UwbLocalize, UwbLocalizeAck,
                             anchor_address, decode_uwb)
from uwbloc.scenario import default_mapping

from ..calibrate.room import build_room
from .conftest import in_process, one_line_error
from .fake_base import FakeBase, pairs_at

# calibrate's default anchors: 0-5
ROOM = {0: (0, 0, 0.2), 1: (0, 6, 0.2), 2: (6, 0, 0.2), 3: (6, 6, 0.2), 4: (2, 3, 2.9), 5: (4, 3, 2.9)}


def true_mm(i: int, j: int) -> int:
    return int(round(float(np.linalg.norm(np.subtract(ROOM[i], ROOM[j]))) * 1000))


def test_every_pair_at_five_metres_is_no_room(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "anchors.yaml"
    for delays in ("auto", "off"):
        with FakeBase(pairs_at(lambda i, j: 5000)) as base:
            code, stdout, err = in_process(capsys, "calibrate", "--port", base.path, "--quiet", "--delays", delays,
                                           "--out", str(out))
        assert code == 2 and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
        assert any(why in err for why in ("antenna-delay offset", "no placement", "cm apart")), err
        assert not out.exists()                              # no anchors file from impossible distances


def test_readings_beyond_uwb_range_are_dropped_and_named(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    far = lambda i, j: 2_147_483_000 if 5 in (i, j) else true_mm(i, j)  # noqa: E731
    js = tmp_path / "cal.json"
    with FakeBase(pairs_at(far)) as base:
        code, stdout, err = in_process(capsys, "calibrate", "--port", base.path, "--quiet", "--json", str(js))
    assert code == 0, err
    assert "beyond the 300 m" in stdout and "4-5" in stdout
    d = json.loads(js.read_text())
    assert "5" not in d["anchors"] and max(abs(a["offset_m"]) for a in d["anchors"].values()) < 0.01
    with FakeBase(pairs_at(lambda i, j: 2_147_483_000)) as base:
        one_line_error(capsys, "calibrate", "--port", base.path, "--quiet", needles=("only 0 anchors",))


def test_a_sequence_with_no_reading_is_run_again(capsys) -> None:  # type: ignore[no-untyped-def]
    good = pairs_at(true_mm)
    starts: list[int] = []

    def script(start: SerialStartLocalize):  # type: ignore[no-untyped-def]
        starts.append(start.session)
        if len(starts) == 1:  # the first sequence: nobody answered
            return [SerialLocalizeDone(session=start.session, anchor=0, answered_mask=0, missing_mask=0x3F,
                                       end=LocalizeEnd.GAVE_UP)]
        return good(start)

    with FakeBase(script) as base:
        code, _, err = in_process(capsys, "calibrate", "--port", base.path, "--ids", "0-5")
    assert code == 0, err
    assert len(starts) == 2 and starts[0] != starts[1]
    assert "starting again (2 of 3)" in err


def test_a_lost_ack_and_a_lost_repeat_do_not_start_the_turn_under_the_senders_repeats() -> None:
    """The holder waits as long as the sender may still repeat the token, and acknowledges the
    repeat it hears; before, it started ranging after two ACK timeouts, while the sender repeated."""
    room = build_room({1: 0.0, 2: 3.0, 3: 6.0, 4: 9.0})
    lost: dict[str, bytes] = {}

    def drop(frame: bytes, port: object) -> bool:  # for every receiver alike
        m = decode_uwb(frame)
        if isinstance(m, UwbLocalizeAck) and m.hdr.src == anchor_address(2) and "ack" not in lost:
            lost["ack"] = frame
        elif isinstance(m, UwbLocalize) and m.hdr.src == anchor_address(1) and m.hdr.dst == anchor_address(2) \
                and "ack" in lost and "repeat" not in lost:
            lost["repeat"] = frame
        return frame in lost.values()

    room.air.drop = drop
    room.start(rangings=2)
    room.run_until_final()
    a1, a2 = room.anchors[1].engine, room.anchors[2].engine
    assert set(lost) == {"ack", "repeat"}
    assert a1.localize_counters["tokens_sent"] == 3       # the token, a lost repeat, a repeat acknowledged
    assert a2.localize_counters["duplicates"] == 1 and a2.localize_counters["tokens_taken"] == 1
    assert room.final().answered_mask == 0b1111


def test_the_four_anchor_room_that_lost_its_sequence(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    """Seed 1 of this room: the base station's token to anchor 1 lost its ACK and its first repeat."""
    m = default_mapping("ideal")  # the sequence is the point here, not the radios' errors
    for a in (4, 6):
        m["anchors"].pop(a)
    (tmp_path / "room4.yaml").write_text(yaml.safe_dump(m))
    js = tmp_path / "cal.json"
    code, _, err = in_process(capsys, "calibrate", "--sim", "--scenario", str(tmp_path / "room4.yaml"), "--seed", "1",
                              "--json", str(js))
    assert code == 0, err
    assert "starting again" not in err                     # the firmware's fix, not the retry
    d = json.loads(js.read_text())
    assert d["run"]["readings"] > 0.9 * d["run"]["expected"] and d["truth"]["rms_m"] < 0.05
