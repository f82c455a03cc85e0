"""Real cflib over udp:// to the simulated Crazyflie's CRTP server: connection set-up, the app
channel, timeouts, lost links, the TOC cache, log blocks and parameters."""
from __future__ import annotations

import json
import socket
import threading
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from uwbloc.link.cflib_link import CflibTransport, LinkEvent, NoDongleError, ReconnectingTransport
from uwbloc.link.transport import LinkError
from uwbloc.sim.crtp_server import CrtpUdpServer

from .cflib_params import LogSample, get_param, log_names, set_param, start_log
from .conftest import EchoDevice

Make = Callable[..., CflibTransport]


def free_udp_port() -> int:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def test_connects_and_round_trips(server: CrtpUdpServer, transports: Make) -> None:
    t = transports(server.uri)
    t.open()
    assert t.is_open and t.connect_time_s is not None and t.connect_time_s < 1.0
    t.open()  # idempotent: `with` on an opened transport does not connect twice
    assert t.stats.connects == 1
    for i in range(50):
        assert t.request(bytes([i]), 0.5) == b"R" + bytes([i])
    assert t.stats.replies == 50 and t.stats.timeouts == 0
    with pytest.raises(ValueError, match="31 bytes exceeds 30"):
        t.request(bytes(31), 0.1)


def test_request_timeout_returns_none(server: CrtpUdpServer, transports: Make) -> None:
    t = transports(server.uri)
    t.open()
    t0 = time.monotonic()
    assert t.request(b"mute", 0.1) is None  # the handler answers nothing
    assert 0.09 <= time.monotonic() - t0 < 0.5
    assert t.stats.timeouts == 1
    assert t.request(b"x", 0.5) == b"Rx"  # the link is still fine


def test_accept_filters_and_late_replies_are_dropped(transports: Make) -> None:
    def slow(req: bytes, now: float) -> bytes:
        if req == b"slow":
            time.sleep(0.15)
        return b"R" + req

    with CrtpUdpServer(slow, port=0) as s:
        t = transports(s.uri)
        t.open()
        assert t.request(b"a", 0.2, accept=lambda r: r == b"Rb") is None  # not what we wait for
        assert t.stats.rejected == 1
        assert t.request(b"slow", 0.05) is None  # its reply comes 0.15 s later ...
        time.sleep(0.2)
        assert t.request(b"c", 0.5) == b"Rc"  # ... and is not taken for this one's
        assert t.stats.stale_dropped == 1


def test_toc_cache_makes_the_second_connection_cheap(server: CrtpUdpServer, transports: Make,
                                                     cache_dir: Path) -> None:
    first = transports(server.uri)
    first.open()
    first.close()
    files = sorted(cache_dir.glob("*.json"))
    assert len(files) == 2  # log TOC and param TOC, each under its CRC
    names = {e["group"] + "." + e["name"]
             for f in files for g in json.loads(f.read_text()).values() for e in g.values()}
    assert {"test.counter", "stabilizer.roll", "test.limit"} <= names
    before = server.stats.packets_in
    second = transports(server.uri)
    second.open()
    # From the cache: no TOC item requests, only source, version, log reset, two TOC infos, memory.
    assert server.stats.packets_in - before <= 8
    assert log_names(second) == ["stabilizer.roll", "test.counter", "test.gain"]


def test_log_block_delivers_values(server: CrtpUdpServer, transports: Make) -> None:
    t = transports(server.uri)
    t.open()
    stream = start_log(t, ["test.counter", "test.gain", "stabilizer.roll"], 10)
    samples: list[LogSample] = []
    t0 = time.monotonic()
    while len(samples) < 10 and time.monotonic() - t0 < 2.0:
        s = stream.get(0.5)
        if s is not None:
            samples.append(s)
    stream.stop()
    assert len(samples) == 10
    assert all(s.values["test.gain"] == 1.5 and s.values["stabilizer.roll"] == -2.5 for s in samples)
    counters = [s.values["test.counter"] for s in samples]
    assert counters == sorted(counters) and counters[-1] > counters[0]
    span_ms = samples[-1].timestamp_ms - samples[0].timestamp_ms
    assert 60 <= span_ms <= 200  # nine 10-ms periods, with scheduling slack
    with pytest.raises(ValueError, match="multiple of 10 ms"):
        start_log(t, ["test.gain"], 15)
    with pytest.raises(ValueError, match="not in the log TOC"):
        start_log(t, ["test.missing"], 10)


def test_param_write_changes_the_device(server: CrtpUdpServer, device: EchoDevice, transports: Make) -> None:
    t = transports(server.uri)
    t.open()
    assert get_param(t, "test.limit") == "300"
    assert set_param(t, "test.limit", 450) == "450"
    assert device.limit == 450
    assert set_param(t, "test.limit", 5000) == "450"  # refused by the device: the echo says so
    assert set_param(t, "test.gain", 0.25) == "0.25" and device.gain == 0.25
    with pytest.raises(ValueError, match="read-only"):
        set_param(t, "test.version", 1)
    with pytest.raises(ValueError, match="no parameter 'test.nope'"):
        set_param(t, "test.nope", 1)


def test_connection_refused_is_quick_and_one_line(transports: Make) -> None:
    port = free_udp_port()
    t = transports(f"udp://127.0.0.1:{port}")
    t0 = time.monotonic()
    with pytest.raises(LinkError) as e:
        t.open()
    assert time.monotonic() - t0 < 1.0
    msg = str(e.value)
    assert "connection refused" in msg and f"--serve-udp {port}" in msg and "\n" not in msg


def test_connection_timeout_when_nothing_answers(transports: Make) -> None:
    mute = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)  # bound, so no ICMP refusal either
    mute.bind(("127.0.0.1", 0))
    try:
        t = transports(f"udp://127.0.0.1:{mute.getsockname()[1]}", connect_timeout_s=0.3)
        t0 = time.monotonic()
        with pytest.raises(LinkError, match=r"no connection within 0\.3 s"):
            t.open()
        assert time.monotonic() - t0 < 1.5
    finally:
        mute.close()


def test_no_dongle_fails_fast_in_one_line() -> None:
    from cflib.drivers import crazyradio
    if crazyradio.get_serials():
        pytest.skip("a Crazyradio is plugged in")
    t0 = time.monotonic()
    with pytest.raises(NoDongleError) as e:
        CflibTransport("radio://0/80/2M/E7E7E7E7E7").open()
    assert time.monotonic() - t0 < 2.0
    msg = str(e.value)
    assert msg.startswith("no Crazyradio found (is the dongle plugged in?") and "\n" not in msg


def test_lost_link_raises(server: CrtpUdpServer, transports: Make) -> None:
    t = transports(server.uri)
    t.open()
    assert t.request(b"a", 0.5) == b"Ra"
    server.stop()
    t0 = time.monotonic()
    with pytest.raises(LinkError) as e:
        for _ in range(20):  # the first send after the stop draws the ICMP refusal
            t.request(b"b", 0.2)
    assert time.monotonic() - t0 < 2.5  # ICMP at once; up to 1 s more when cflib's send, not its recv, sees it
    assert "link lost" in str(e.value) and "\n" not in str(e.value)
    assert not t.is_open
    with pytest.raises(LinkError, match="link lost"):
        t.request(b"c", 0.1)  # stays lost until reconnected


def test_silence_counts_as_a_lost_link(server: CrtpUdpServer, transports: Make) -> None:
    t = transports(server.uri, silence_timeout_s=0.3)
    t.open()
    t0 = time.monotonic()
    with pytest.raises(LinkError, match="no packet from the Crazyflie for"):
        for _ in range(20):
            assert t.request(b"mute", 0.1) is None
    assert 0.3 <= time.monotonic() - t0 < 2.0
    t.reconnect()
    assert t.request(b"x", 0.5) == b"Rx"


def test_reconnecting_transport_survives_a_server_restart(device: EchoDevice, transports: Make) -> None:
    first = CrtpUdpServer(device.handle, port=0).start()
    port = first.port
    events: list[LinkEvent] = []
    r = ReconnectingTransport(transports(first.uri), retry_for_s=5.0, backoff_s=(0.02, 0.2),
                              on_event=events.append)
    r.open()
    assert r.request(b"1", 0.5) == b"R1"
    first.stop()
    restarted: list[CrtpUdpServer] = []

    def restart() -> None:
        time.sleep(0.5)
        restarted.append(CrtpUdpServer(device.handle, port=port).start())

    th = threading.Thread(target=restart)
    th.start()
    try:
        t0 = time.monotonic()
        reply = None
        for _ in range(50):  # the first request after the stop recovers (blocking) and resends
            reply = r.request(b"2", 0.5)
            if reply is not None:
                break
        took = time.monotonic() - t0
        th.join(2.0)
        assert reply == b"R2"
        assert 0.5 <= took < 3.0  # soon after the restart: the backoff is capped at 0.2 s
        kinds = [e.kind for e in events]
        assert kinds[0] == "lost" and kinds[-1] == "restored" and "attempt_failed" in kinds
        assert r.stats.outages == 1 and r.stats.restored == 1 and r.stats.attempts == len(kinds) - 1
        assert r.request(b"3", 0.5) == b"R3"
    finally:
        th.join(2.0)
        for s in restarted:
            s.stop()


def test_reconnecting_transport_gives_up_at_its_deadline(server: CrtpUdpServer, transports: Make) -> None:
    r = ReconnectingTransport(transports(server.uri), retry_for_s=0.5, backoff_s=(0.05, 0.1))
    r.open()
    server.stop()
    t0 = time.monotonic()
    with pytest.raises(LinkError) as e:
        for _ in range(20):
            r.request(b"x", 0.2)
    assert 0.5 <= time.monotonic() - t0 < 3.0
    msg = str(e.value)
    assert "not restored after" in msg and "attempt(s)" in msg and "\n" not in msg


def test_retry_open_waits_for_a_late_simulator(device: EchoDevice, transports: Make) -> None:
    port = free_udp_port()
    late: list[CrtpUdpServer] = []
    th = threading.Timer(0.3, lambda: late.append(CrtpUdpServer(device.handle, port=port).start()))
    th.start()
    try:
        r = ReconnectingTransport(transports(f"udp://127.0.0.1:{port}"), retry_for_s=3.0, retry_open=True)
        r.open()
        assert r.request(b"up", 0.5) == b"Rup"
    finally:
        th.join(2.0)
        for s in late:
            s.stop()


def test_cflib_udp_scan_finds_the_simulator(device: EchoDevice) -> None:
    from cflib.crtp.udpdriver import UdpDriver
    for port in range(19850, 19860):  # the ports cflib's udp driver probes with a null packet
        try:
            server = CrtpUdpServer(device.handle, port=port).start()
        except ValueError:
            continue  # taken by something else on this machine
        break
    else:
        pytest.skip("all of cflib's udp scan ports are in use")
    try:
        found = [u for u, _ in UdpDriver().scan_interface()]
        assert server.uri in found
    finally:
        server.stop()


def test_dongle_vanishing_after_the_check_is_still_a_dongle_error(monkeypatch: pytest.MonkeyPatch) -> None:
    from cflib.drivers import crazyradio

    import uwbloc.link.cflib_link as cflib_link
    if crazyradio.get_serials():
        pytest.skip("a Crazyradio is plugged in")
    monkeypatch.setattr(cflib_link, "check_dongle", lambda uri: None)  # cflib itself finds none
    t0 = time.monotonic()
    with pytest.raises(NoDongleError) as e:
        CflibTransport("radio://0/80/2M/E7E7E7E7E7", cache_dir=None, connect_timeout_s=3.0).open()
    assert time.monotonic() - t0 < 2.0
    assert "no Crazyradio found" in str(e.value) and "\n" not in str(e.value)
