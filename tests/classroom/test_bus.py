"""The bus on loopback: publish/subscribe, kept samples for late joiners, services, presence;
the router's access control (each station only under its own prefix, nobody without its key);
a station that waits for its teacher and outlives the teacher's restart."""
from __future__ import annotations

import threading

import pytest

from uwbloc.classroom import keys
from uwbloc.classroom.bus import Bus, BusConfig, BusError, ServiceError, check_endpoint

from .conftest import Buses, wait_until

pytestmark = pytest.mark.timeout(60)


def connected(bus) -> bool:  # type: ignore[no-untyped-def]
    return bus.routers() > 0


def test_publish_subscribe_history_service_presence(buses: Buses) -> None:
    router = buses.router()
    state = router.publisher(keys.UWB_STATE, history=True)
    state.put(b"revision 1")
    router.serve(keys.UWB_SERVICE, lambda key, payload: b"answer to " + (payload or b"nothing"))
    seen, present = [], []
    router.subscribe(keys.ALL_POSES, lambda k, p: seen.append((k, p)))
    router.watch_presence(keys.ALL_ALIVE, lambda k, alive: present.append((k, alive)))

    cf1 = buses.client("cf1")
    assert wait_until(lambda: connected(cf1))
    kept = []
    cf1.subscribe(keys.UWB_STATE, lambda k, p: kept.append(p), history=True)
    assert wait_until(lambda: kept == [b"revision 1"]), kept  # a late joiner gets the state at once
    state.put(b"revision 2")
    assert wait_until(lambda: kept[-1:] == [b"revision 2"])

    token = cf1.announce(keys.alive("cf1"))
    assert wait_until(lambda: (keys.alive("cf1"), True) in present)
    pub = cf1.publisher(keys.pose("cf1"))
    for i in range(20):
        pub.put(b"%d" % i)
    assert wait_until(lambda: len(seen) == 20)
    assert [p for _, p in seen] == [b"%d" % i for i in range(20)]  # in order, none lost
    replies = cf1.query(keys.UWB_SERVICE, b"q", timeout_s=2.0)
    assert [(r.ok, r.payload) for r in replies] == [(True, b"answer to q")]
    token.close()
    assert wait_until(lambda: (keys.alive("cf1"), False) in present)


def test_a_service_refusal_and_a_callback_bug_keep_the_session(buses: Buses) -> None:
    router = buses.router()

    def refuse(key: str, payload: bytes | None) -> bytes:
        raise ServiceError("not today")
    router.serve(f"{keys.SERVICES}/refuse", refuse)
    router.serve(f"{keys.SERVICES}/bug", lambda k, p: 1 / 0)  # type: ignore[return-value]
    seen = []

    def flaky(k: str, p: bytes) -> None:
        seen.append(p)
        if p == b"boom":
            raise RuntimeError("a bug in a callback")
    router.subscribe(keys.ALL_POSES, flaky)
    cf1 = buses.client("cf1")
    assert wait_until(lambda: connected(cf1))
    assert [(r.ok, r.payload) for r in cf1.query(f"{keys.SERVICES}/refuse", timeout_s=2)] == [(False, b"not today")]
    assert [r.ok for r in cf1.query(f"{keys.SERVICES}/bug", timeout_s=2)] == [False]
    for p in (b"boom", b"after"):
        cf1.publisher(keys.pose("cf1")).put(p)
    assert wait_until(lambda: seen == [b"boom", b"after"])
    assert router.stats.callback_errors == 2


def test_access_control_each_station_under_its_own_prefix(buses: Buses) -> None:
    router = buses.router()
    poses, present = [], []
    router.subscribe(f"{keys.STUDENTS}/**", lambda k, p: poses.append((k, p)))
    router.watch_presence(keys.ALL_ALIVE, lambda k, alive: present.append(k))
    cf1, cf2 = buses.client("cf1"), buses.client("cf2")
    assert wait_until(lambda: connected(cf1) and connected(cf2))
    victim = []
    cf2.subscribe(keys.pose("cf2"), lambda k, p: victim.append(p))
    cf1.announce(keys.alive("cf2"))          # pretending to be cf2
    cf1.publisher(keys.pose("cf2")).put(b"forged")
    cf1.publisher(keys.pose("cf1")).put(b"own")
    cf2.publisher(keys.pose("cf2")).put(b"cf2's own")
    assert wait_until(lambda: len(poses) >= 2)
    wait_until(lambda: False, 0.3)  # time for anything else to arrive
    assert sorted(p for _, p in poses) == [b"cf2's own", b"own"]
    assert victim == [b"cf2's own"]  # the forged pose reached nobody
    assert keys.alive("cf2") not in present


def test_only_the_teacher_asks_a_station(buses: Buses) -> None:
    router = buses.router()
    cf1, cf2 = buses.client("cf1"), buses.client("cf2")
    asked = []
    cf2.serve(keys.select("cf2"), lambda k, p: asked.append(p) or b"ok")  # type: ignore[func-returns-value]
    assert wait_until(lambda: connected(cf1) and connected(cf2))
    assert wait_until(lambda: bool(router.query(keys.select("cf2"), b"from the teacher", timeout_s=0.5)), 5)
    assert cf1.query(keys.select("cf2"), b"from cf1", timeout_s=1.0) == []
    assert b"from cf1" not in asked


def test_no_key_no_bus(buses: Buses) -> None:
    router = buses.router()
    seen = []
    router.subscribe(f"{keys.STUDENTS}/**", lambda k, p: seen.append(p))
    for user, password in (("cf1", "wrong"), (None, None), ("nobody", "x")):
        with pytest.raises(BusError, match="cannot open the bus"):  # the router refuses the connection
            buses.client(user, password, wait_s=0.0)
    observer = buses.client("observer")
    assert wait_until(lambda: connected(observer))
    got = []
    observer.subscribe(keys.ALL_POSES, lambda k, p: got.append(p))  # an observer reads every station
    observer.publisher(keys.pose("cf1")).put(b"observer")           # but publishes nothing
    cf1 = buses.client("cf1")
    wait_until(lambda: False, 0.3)
    cf1.publisher(keys.pose("cf1")).put(b"cf1")
    assert wait_until(lambda: b"cf1" in got)
    assert seen == [b"cf1"]  # the observer's own put went nowhere (its session echoes it to itself only)


def test_a_station_waits_for_its_teacher_and_survives_a_restart(buses: Buses) -> None:
    waits: list[str] = []
    opened: list[Bus] = []
    starting = threading.Thread(target=lambda: opened.append(Bus(
        BusConfig(mode="client", connect=(buses.endpoint,), user="cf1", password=buses.secrets.station_keys["cf1"],
                  open_wait_s=20.0), on_wait=waits.append)))
    starting.start()  # no teacher yet: the station waits for it
    assert wait_until(lambda: bool(waits), 5.0) and "waiting for the teacher" in waits[0]
    first = buses.router()
    starting.join(timeout=10)
    assert opened, "the station did not connect once its teacher was up"
    cf1 = buses._keep(opened[0])
    first.close()
    kept = []
    cf1.subscribe(keys.UWB_STATE, lambda k, p: kept.append(p), history=True)
    cf1.announce(keys.alive("cf1"))
    for generation in (b"teacher again", b"and again"):
        router = buses.router()
        present: list[tuple[str, bool]] = []
        router.watch_presence(keys.ALL_ALIVE, lambda k, alive, seen=present: seen.append((k, alive)))
        router.publisher(keys.UWB_STATE, history=True).put(generation)
        assert wait_until(lambda seen=present: (keys.alive("cf1"), True) in seen, 10), generation
        assert wait_until(lambda g=generation: g in kept, 10), (generation, kept)  # kept sample of a new teacher
        router.close()


def test_bad_configuration() -> None:
    for ep in ("127.0.0.1:7447", "tcp/127.0.0.1", "tcp/:7447", "carrier-pigeon/x:1", "tcp/h:99999"):
        with pytest.raises(BusError):
            check_endpoint(ep)
    with pytest.raises(BusError):
        BusConfig(mode="broker")


def test_a_station_asks_the_uwb_manager(teacher) -> None:  # type: ignore[no-untyped-def]
    from uwbloc.classroom.schema import UwbState

    teacher.load_anchor_text("1: {x: 0, y: 0, z: 0}\n2: {x: 0, y: 6, z: 0}\n3: {x: 6, y: 0, z: 0}\n"
                             "4: {x: 6, y: 6, z: 2}\n", "room.yaml")
    with Bus(BusConfig(mode="client", connect=teacher.config.listen, user="cf1",
                       password=teacher.secrets.station_keys["cf1"], open_wait_s=5.0)) as cf1:
        assert wait_until(lambda: connected(cf1))
        replies = cf1.query(keys.UWB_SERVICE, timeout_s=2.0)
    assert len(replies) == 1 and replies[0].ok
    st = UwbState.decode(replies[0].payload)
    assert st == teacher.manager.state and st.anchors[4] == (6.0, 6.0, 2.0)


def test_motion_capture_through_the_motioncapture_package_reaches_the_station(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from uwbloc.classroom.mocap import MotionCaptureSource, parse_mocap
    from uwbloc.classroom.schema import MocapPose

    from .conftest import make_teacher

    source = parse_mocap("mock:cf1(1.0,2.0,0.5,1,0,0,0);stranger(0,0,0,1,0,0,0)")
    assert isinstance(source, MotionCaptureSource)
    teacher = make_teacher(tmp_path, mocap=source).start()
    try:
        with Bus(BusConfig(mode="client", connect=teacher.config.listen, user="cf1",
                           password=teacher.secrets.station_keys["cf1"], open_wait_s=5.0)) as cf1:
            frames: list[MocapPose] = []
            cf1.subscribe(keys.mocap("cf1"), lambda k, p: frames.append(MocapPose.decode(p)))
            assert wait_until(lambda: len(frames) >= 10, 10.0)
        assert frames[-1].position == pytest.approx((1.0, 2.0, 0.5)) and frames[-1].quaternion == (0.0, 0.0, 0.0, 1.0)
        assert frames[-1].seq > frames[0].seq
        health = teacher.snapshot()["mocap"]
        assert health["bodies"] == 2 and health["rate_hz"] > 0 and health["error"] is None
        assert teacher.snapshot()["students"]["cf1"]["mocap"] == pytest.approx([1.0, 2.0, 0.5])
        assert "stranger" not in teacher.snapshot()["students"]  # a rigid body that is no registered Crazyflie
    finally:
        teacher.stop()
