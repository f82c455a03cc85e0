"""Every classroom message through its one encoding, and every way a payload can be wrong:
refused with a reason, never any other exception."""
from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uwbloc.classroom.areas import Area
from uwbloc.classroom.schema import (MAX_MESSAGE_BYTES, AnchorEvent, Assignment, MessageError, MocapPose,
                                     SelectRequest, StationPose, StationStatus, UwbState)

SAMPLES = [
    StationPose(cf="cf1", seq=7, t=1.5e9, sent=1.5e9 + 0.002, source="uwb", position=(1.0, 2.0, 0.5),
                velocity=(0.1, 0.0, -0.1), attitude_deg=(1.0, -2.0, 90.0), status="ok", fallback=True,
                area="outside", latency_ms=4.5),
    StationPose(cf="cf2", seq=0, t=1.0, sent=1.0, source="mocap", position=(0.0, 0.0, 0.0),
                quaternion=(0.0, 0.0, 0.0, 1.0)),
    MocapPose("cf1", 3, 1.0, (1.0, 2.0, 3.0), (0.0, 0.0, 0.0, 1.0)),
    UwbState(revision=4, anchors={1: (0.0, 0.0, 0.2), 16: (6.0, 6.0, 2.9)}, uwb_allowed=True, calibrated=True,
             anchor_source="calibration", changed=12.5),
    UwbState(revision=0),
    Assignment("cf1", "E7E7E7E701", "radio://0/80/2M/E7E7E7E701", "Alice", Area((0, 0, 0), (1, 2, 2)), 9),
    Assignment("cf2", "E7E7E7E702", "sim://"),
    StationStatus(cf="cf1", sent=3.0, use_uwb=True, source="none", anchors={3: "dead"}, mocap_age_ms=None),
    AnchorEvent("cf1", 2.0, 3, "dead", "anchor 3: no successful ranging for 0.8 s"),
    SelectRequest(True),
]


@pytest.mark.parametrize("msg", SAMPLES, ids=lambda m: m.KIND)
def test_round_trip(msg) -> None:  # type: ignore[no-untyped-def]
    data = msg.encode()
    assert json.loads(data)["v"] == 1 and json.loads(data)["kind"] == msg.KIND
    assert type(msg).decode(data) == msg


def test_unknown_fields_are_ignored_within_a_version() -> None:
    d = json.loads(SAMPLES[2].encode())
    d["exposure_us"] = 500  # a field a later 1.x writer adds
    assert MocapPose.decode(json.dumps(d).encode()) == SAMPLES[2]


def _pose(**changes: object) -> bytes:
    d = json.loads(SAMPLES[0].encode())
    d.update(changes)
    return json.dumps(d).encode()


@pytest.mark.parametrize("data, reason", [
    (b"\xff\xfe", "malformed"),
    (b"not json", "malformed"),
    (b"[1, 2]", "malformed"),
    (b"{" * 100000, "oversized"),
    (b'{"v": 2, "kind": "pose"}', "version"),
    (b'{"kind": "pose"}', "version"),
    (b'{"v": 1, "kind": "mocap"}', "kind"),
    (_pose(position=[1, 2]), "field"),
    (_pose(position=[1, 2, "3"]), "field"),
    (_pose(seq=-1), "field"),
    (_pose(seq=True), "field"),
    (_pose(t=None), "field"),
    (_pose(source="vicon"), "field"),
    (_pose(cf="cf/../x"), "field"),
    (_pose(cf="*"), "field"),
    (_pose(area="maybe"), "field"),
    (_pose(fallback="yes"), "field"),
    (_pose(status="x" * 600), "field"),
    (b'{"v": 1, "kind": "pose", "cf": "cf1"}', "field"),
    (_pose(position=[1e400, 0, 0]), "field"),
])
def test_bad_payloads_are_refused_with_a_reason(data: bytes, reason: str) -> None:
    with pytest.raises(MessageError) as e:
        StationPose.decode(data)
    assert e.value.reason == reason, str(e.value)


def test_json_nan_is_refused() -> None:
    with pytest.raises(MessageError):
        StationPose.decode(_pose(latency_ms=float("nan")).replace(b"NaN", b"NaN"))
    with pytest.raises(ValueError):  # and nothing encodes one
        StationPose(cf="cf1", seq=0, t=0.0, sent=0.0, source="uwb", position=(float("nan"), 0.0, 0.0)).encode()


def test_anchor_and_area_checks() -> None:
    # Anchor ids are 0-255 (as the Crazyflie numbers them), written in plain decimal.
    wide = json.loads(SAMPLES[3].encode())
    wide["anchors"] = {"0": [0, 0, 0.2], "255": [6, 6, 2.9]}
    assert set(UwbState.decode(json.dumps(wide).encode()).anchors) == {0, 255}
    for key in ("256", "-1", "07", "+7", "\u00b2", "x"):
        bad_anchor = json.loads(SAMPLES[3].encode())
        bad_anchor["anchors"][key] = [0, 0, 0]
        with pytest.raises(MessageError, match="0-255"):
            UwbState.decode(json.dumps(bad_anchor).encode())
    too_many = json.loads(SAMPLES[3].encode())
    too_many["anchors"] = {str(i): [i, 0, 0] for i in range(17)}
    with pytest.raises(MessageError, match="at most 16"):
        UwbState.decode(json.dumps(too_many).encode())
    bad_area = json.loads(SAMPLES[5].encode())
    bad_area["area"] = {"min": [0, 0, 0], "max": [0, 1, 1]}
    with pytest.raises(MessageError, match="exceed"):
        Assignment.decode(json.dumps(bad_area).encode())


json_values = st.recursive(st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=20),
                           lambda kids: st.lists(kids, max_size=5) | st.dictionaries(st.text(max_size=8), kids,
                                                                                      max_size=6),
                           max_leaves=30)
KINDS = [StationPose, MocapPose, UwbState, Assignment, StationStatus, AnchorEvent, SelectRequest]


@settings(max_examples=150, deadline=None)
@given(st.binary(max_size=300))
def test_fuzz_bytes(data: bytes) -> None:
    for cls in KINDS:
        try:
            cls.decode(data)
        except MessageError:
            pass


@settings(max_examples=150, deadline=None)
@given(st.sampled_from(KINDS), st.dictionaries(st.sampled_from(["cf", "seq", "t", "sent", "source", "position",
                                                                  "anchors", "area", "revision", "use_uwb",
                                                                  "quaternion", "anchor", "event", "message"]),
                                                 json_values, max_size=10))
def test_fuzz_messages_with_the_right_envelope(cls, fields) -> None:  # type: ignore[no-untyped-def]
    d = {"v": 1, "kind": cls.KIND, **fields}
    try:
        data = json.dumps(d).encode()
    except ValueError:
        return
    try:
        cls.decode(data)
    except MessageError:
        pass


def test_the_limit_is_checked_before_parsing() -> None:
    assert len(SAMPLES[3].encode()) < MAX_MESSAGE_BYTES
    with pytest.raises(MessageError) as e:
        UwbState.decode(b" " * (MAX_MESSAGE_BYTES + 1))
    assert e.value.reason == "oversized"
