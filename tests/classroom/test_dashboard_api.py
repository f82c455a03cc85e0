"""The dashboard's JSON API through Starlette's test client, with a real teacher behind it:
the state's fields, the localisation tab's rules, and every refused request (no or wrong
secret, malformed, oversized) answered in one line, counted, and changing nothing."""
from __future__ import annotations

import json
import warnings

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

with warnings.catch_warnings():  # Starlette's test client warns about the httpx it is built on
    warnings.simplefilter("ignore")
    from starlette.testclient import TestClient

from uwbloc.classroom.dashboard import create_app
from uwbloc.classroom.dashboard.app import MAX_BODY_BYTES

from .conftest import ROOM_FILE, make_teacher

pytestmark = pytest.mark.timeout(120)


@pytest.fixture(scope="module")
def shared(tmp_path_factory):  # type: ignore[no-untyped-def]
    """One teacher for the tests that must change nothing."""
    t = make_teacher(tmp_path_factory.mktemp("shared")).start()
    try:
        with TestClient(create_app(t)) as c:
            c.headers["Authorization"] = f"Bearer {t.secrets.token}"
            yield c
    finally:
        t.stop()


@pytest.fixture
def client(teacher):  # type: ignore[no-untyped-def]
    with TestClient(create_app(teacher)) as c:
        c.headers["Authorization"] = f"Bearer {teacher.secrets.token}"
        yield c


def state(client: TestClient) -> dict:
    r = client.get("/api/state")
    assert r.status_code == 200 and r.headers["cache-control"] == "no-store"
    return r.json()


def test_state_has_the_documented_fields(client: TestClient) -> None:
    s = state(client)
    for key in ("anchors", "uwb_allowed", "calibrated", "students", "anchor_health", "mocap", "refused",
                "calibration", "anchor_source", "revision"):
        assert key in s
    assert set(s["students"]) == {"cf1", "cf2"}
    for field in ("connected", "source", "pose_rate_hz", "latency_ms", "area", "status"):
        assert field in s["students"]["cf1"]
    assert s["students"]["cf1"]["connected"] is False and s["students"]["cf1"]["status"] == "gone"


def test_the_localisation_tab_end_to_end(client: TestClient) -> None:
    assert client.post("/api/uwb", json={"allowed": True}).status_code == 409  # no anchors yet
    r = client.post("/api/anchors", json={"yaml": ROOM_FILE, "name": "room.yaml"})
    assert r.status_code == 200, r.text
    s = state(client)
    assert s["anchor_source"] == "file" and not s["calibrated"] and s["anchors"]["5"] == [2.0, 3.0, 2.9]
    assert client.post("/api/offset", json={"z": 0.1}).status_code == 409  # not for a manual file
    assert client.post("/api/mirror").status_code == 409
    assert client.post("/api/uwb", json={"allowed": True}).status_code == 200
    r = client.post("/api/calibrate")
    assert r.status_code == 200, r.text
    s = state(client)
    assert s["calibrated"] and s["anchor_source"] == "calibration" and s["calibration"]["last"].startswith("ok")
    z_before = s["anchors"]["1"][2]
    assert client.post("/api/offset", json={"z": 0.2}).status_code == 200
    assert state(client)["anchors"]["1"][2] == pytest.approx(z_before + 0.2)
    assert client.post("/api/mirror").status_code == 200
    assert state(client)["anchors"]["1"][2] == pytest.approx(-(z_before + 0.2))
    assert client.post("/api/area", json={"cf": "cf1", "min": [0, 0, 0], "max": [3, 3, 2]}).status_code == 200
    assert state(client)["students"]["cf1"]["area"] == {"min": [0, 0, 0], "max": [3, 3, 2]}
    assert client.post("/api/area", json={"cf": "cf1", "area": None}).status_code == 200
    assert state(client)["students"]["cf1"]["area"] is None
    assert state(client)["refused"].get("http_refused") == 3


@pytest.mark.parametrize("headers", [{}, {"Authorization": "Bearer wrong"}, {"Authorization": "Basic abc"},
                                     {"Authorization": "Bearer "}])
def test_a_write_without_the_token_is_refused(client: TestClient, teacher, headers) -> None:  # type: ignore[no-untyped-def]
    client.post("/api/anchors", json={"yaml": ROOM_FILE})
    before = state(client)
    c = TestClient(create_app(teacher))
    for path, body in (("/api/uwb", {"allowed": True}), ("/api/anchors", {"yaml": "1: {x: 9, y: 9, z: 9}"}),
                       ("/api/calibrate", {}), ("/api/mirror", {}), ("/api/offset", {"x": 1}),
                       ("/api/area", {"cf": "cf1", "min": [0, 0, 0], "max": [1, 1, 1]}),
                       ("/api/students/cf1/use_uwb", {"use_uwb": True})):
        r = c.post(path, json=body, headers=headers)
        assert r.status_code == 401 and "secret" in r.json()["error"], (path, r.text)
    after = state(client)
    assert after["refused"]["http_token"] == 7
    for key in ("anchors", "uwb_allowed", "calibrated", "revision"):
        assert after[key] == before[key]


def test_a_station_key_opens_only_its_own_tick(client: TestClient, teacher) -> None:  # type: ignore[no-untyped-def]
    c = TestClient(create_app(teacher))
    key2 = teacher.secrets.station_keys["cf2"]
    assert c.post("/api/students/cf1/use_uwb", json={"use_uwb": True},
                  headers={"Authorization": f"Bearer {key2}"}).status_code == 401
    assert c.post("/api/uwb", json={"allowed": False}, headers={"Authorization": f"Bearer {key2}"}).status_code == 401
    r = c.post("/api/students/cf2/use_uwb", json={"use_uwb": True}, headers={"Authorization": f"Bearer {key2}"})
    assert r.status_code == 503 and "not connected" in r.json()["error"]  # the key is right; the station is away
    assert client.post("/api/students/cf9/use_uwb", json={"use_uwb": True}).status_code in (401, 404)


@pytest.mark.parametrize("path, body, status", [
    ("/api/uwb", b"not json", 400), ("/api/uwb", b"[true]", 400), ("/api/uwb", b'{"allowed": "yes"}', 400),
    ("/api/uwb", b'{"allowed": true, "why": 1}', 400), ("/api/uwb", b"{}", 400), ("/api/uwb", b"", 400),
    ("/api/anchors", b'{"yaml": 5}', 400), ("/api/anchors", b'{"yaml": "1: {x: 0}"}', 409),
    ("/api/offset", b'{"x": "1"}', 400), ("/api/offset", b"{}", 400), ("/api/offset", b'{"x": NaN}', 400),
    ("/api/area", b'{"cf": "cf1", "min": [0, 0], "max": [1, 1, 1]}', 400), ("/api/area", b'{"cf": 3}', 400),
    ("/api/area", b'{"cf": "cf9", "min": [0, 0, 0], "max": [1, 1, 1]}', 404),
    ("/api/calibrate", b'{"now": true}', 400), ("/api/uwb", b"\xff\xfe", 400),
])
def test_malformed_requests(shared: TestClient, path: str, body: bytes, status: int) -> None:
    before = state(shared)
    r = shared.post(path, content=body, headers={"Content-Type": "application/json"})
    assert r.status_code == status, r.text
    assert len(r.json()["error"].splitlines()) == 1
    after = state(shared)
    assert after["revision"] == before["revision"] and after["anchors"] == before["anchors"]


def test_oversized_requests(client: TestClient) -> None:
    r = client.post("/api/anchors", content=b"x" * (MAX_BODY_BYTES + 1))
    assert r.status_code == 413

    def chunks():  # no Content-Length: the limit holds as the body streams in
        for _ in range(100):
            yield b"y" * 1024
    r = client.post("/api/anchors", content=chunks())
    assert r.status_code == 413
    assert state(client)["refused"]["http_oversized"] == 2


def test_pages_and_live_state(shared: TestClient) -> None:
    client = shared
    assert "Localisation" in client.get("/").text
    assert "use UWB" in client.get("/student/cf1").text
    assert client.get("/student/..%2F..").status_code == 404
    assert client.get("/static/teacher.js").status_code == 200
    assert "default-src 'self'" in client.get("/").headers["content-security-policy"]
    with client.websocket_connect("/ws") as ws:
        stamps = [json.loads(ws.receive_text())["t"] for _ in range(4)]
    assert stamps == sorted(stamps) and len(set(stamps)) >= 3


methods = st.sampled_from(["GET", "POST", "PUT", "DELETE", "PATCH"])
paths = st.sampled_from(["/api/uwb", "/api/anchors", "/api/calibrate", "/api/offset", "/api/mirror", "/api/area",
                         "/api/students/cf1/use_uwb", "/api/state", "/api/nothing", "/", "/student/cf1"])
bodies = st.one_of(st.binary(max_size=200), st.builds(lambda v: json.dumps(v).encode(), st.dictionaries(
    st.sampled_from(["allowed", "yaml", "x", "y", "z", "cf", "min", "max", "area", "use_uwb", "other"]),
    st.one_of(st.none(), st.booleans(), st.floats(allow_nan=False), st.integers(), st.text(max_size=10),
              st.lists(st.floats(allow_nan=False, allow_infinity=False), max_size=4)), max_size=4)))


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(method=methods, path=paths, body=bodies, auth=st.sampled_from([None, "Bearer nope", "garbage"]))
def test_fuzz_http_without_the_token(teacher, method, path, body, auth) -> None:  # type: ignore[no-untyped-def]
    c = TestClient(create_app(teacher))
    before = teacher.manager.state
    headers = {"Authorization": auth} if auth else {}
    r = c.request(method, path, content=body, headers=headers)
    assert r.status_code < 500, (method, path, body, r.text)
    assert teacher.manager.state == before
