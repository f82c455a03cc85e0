"""The CRTP-over-UDP server byte by byte, with a plain socket (no cflib): framing, the answers
cflib's connection set-up depends on, log blocks and their error codes, parameters, refusals."""
from __future__ import annotations

import errno
import socket
import struct
import time
from collections.abc import Iterator

import pytest

from uwbloc.sim.crtp_server import CrtpUdpServer, ServeError
from uwbloc.sim.crtp_toc import LogVar, ParamVar, Toc, pack_value, split_name

from .conftest import EchoDevice


class Client:
    def __init__(self, port: int) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.connect(("127.0.0.1", port))
        self.sock.settimeout(1.0)

    def send(self, port: int, channel: int, data: bytes = b"") -> None:
        # cflib sets header bits 2-3 (a legacy of the bootloader); the server must ignore them.
        self.sock.send(bytes([port << 4 | 0x0C | channel]) + data)

    def recv(self, timeout: float = 1.0) -> tuple[int, int, bytes] | None:
        self.sock.settimeout(timeout)
        try:
            d = self.sock.recv(64)
        except TimeoutError:
            return None
        return d[0] >> 4, d[0] & 3, d[1:]

    def ask(self, port: int, channel: int, data: bytes = b"") -> tuple[int, int, bytes]:
        self.send(port, channel, data)
        r = self.recv()
        assert r is not None, f"no answer on port {port} channel {channel} to {data.hex()}"
        return r


@pytest.fixture
def client(server: CrtpUdpServer) -> Iterator[Client]:
    c = Client(server.port)
    yield c
    c.sock.close()


def test_link_service_and_null_packets(client: Client) -> None:
    assert client.ask(15, 1) == (15, 1, b"Bitcraze Crazyflie" + bytes(12))  # cflib's "is a Crazyflie"
    assert client.ask(15, 0, b"\x00echo") == (15, 0, b"\x00echo")
    client.sock.send(b"\xff")  # cflib's udp scan probe
    assert client.recv() == (15, 3, b"")
    client.send(15, 2, b"sink")  # the sink swallows
    assert client.recv(0.1) is None


def test_platform_versions(client: Client) -> None:
    port, ch, data = client.ask(13, 1, b"\x00")
    assert (port, ch, data[0]) == (13, 1, 0) and struct.unpack("<i", data[1:5])[0] == 10
    assert client.ask(13, 1, b"\x02")[2][1:] == b"uwbloc simulated Crazyflie"
    assert client.ask(13, 1, b"\x01")[2][1:].startswith(b"uwbloc")
    assert client.ask(13, 0, b"\x03\x01") == (13, 0, b"\x03\x01")  # platform commands are echoed


def test_app_channel_goes_to_the_handler(client: Client, device: EchoDevice, server: CrtpUdpServer) -> None:
    assert client.ask(13, 2, b"\x01\x02") == (13, 2, b"R\x01\x02")
    client.send(13, 2, b"mute")
    assert client.recv(0.1) is None
    assert device.calls == [b"\x01\x02", b"mute"]
    assert (server.stats.app_requests, server.stats.app_replies) == (2, 1)


def test_handler_failures_and_oversized_replies_do_not_stop_the_server() -> None:
    def handler(req: bytes, now: float) -> bytes | None:
        if req == b"boom":
            raise RuntimeError("handler bug")
        if req == b"big":
            return bytes(31)
        return b"ok"
    with CrtpUdpServer(handler, port=0) as s:
        c = Client(s.port)
        c.send(13, 2, b"boom")
        c.send(13, 2, b"big")
        assert c.ask(13, 2, b"x") == (13, 2, b"ok")
        assert s.stats.handler_errors == 1
        c.sock.close()


def test_memory_subsystem_reports_none(client: Client) -> None:
    assert client.ask(4, 0, b"\x01") == (4, 0, b"\x01\x00")
    assert client.ask(4, 0, b"\x02\x00") == (4, 0, b"\x02\x00")


def test_log_toc(client: Client) -> None:
    _, _, info = client.ask(5, 0, b"\x03")
    cmd, count, crc, max_blocks, max_ops = struct.unpack("<BHIBB", info)
    assert (cmd, count, max_blocks, max_ops) == (3, 3, 16, 128)
    assert client.ask(5, 0, b"\x02\x00\x00")[2] == b"\x02\x00\x00\x03test\0counter\0"
    assert client.ask(5, 0, b"\x02\x01\x00")[2] == b"\x02\x01\x00\x07test\0gain\0"
    assert client.ask(5, 0, b"\x02\x03\x00")[2] == b"\x02"  # past the end


def create(client: Client, block: int, *ops: tuple[int, int]) -> int:
    """Create a V2 block of (fetch type, variable id) ops; returns the errno the server answers."""
    body = b"".join(bytes([t]) + struct.pack("<H", v) for t, v in ops)
    _, ch, reply = client.ask(5, 1, bytes([6, block]) + body)
    assert ch == 1 and reply[:2] == bytes([6, block])
    return reply[2]


def test_log_block_life_cycle(client: Client, device: EchoDevice) -> None:
    assert client.ask(5, 1, b"\x05")[2] == b"\x05\x00\x00"  # reset
    assert create(client, 1, (0x03, 0), (0x07, 1), (0x07, 2)) == 0
    assert client.ask(5, 1, b"\x03\x01\x01")[2] == b"\x03\x01\x00"  # start, period 1 x 10 ms
    t0 = time.monotonic()
    packets: list[bytes] = []
    while time.monotonic() - t0 < 0.25 and len(packets) < 100:
        r = client.recv(0.1)
        if r is not None and r[:2] == (5, 2):
            packets.append(r[2])
    assert 15 <= len(packets) <= 30, len(packets)  # 10 ms period for 0.25 s
    block, t_lo, t_mid, t_hi = packets[0][:4]
    counter, gain, roll = struct.unpack("<Iff", packets[0][4:])
    assert block == 1 and (gain, roll) == (1.5, -2.5) and counter >= 1
    stamps = [p[1] | p[2] << 8 | p[3] << 16 for p in packets]
    steps = [b - a for a, b in zip(stamps, stamps[1:])]
    assert sorted(steps)[len(steps) // 2] in (9, 10, 11)
    assert client.ask(5, 1, b"\x04\x01")[2] == b"\x04\x01\x00"  # stop
    for _ in range(5):  # drain what was in flight when it stopped
        if client.recv(0.05) is None:
            break
    assert client.recv(0.1) is None
    assert client.ask(5, 1, b"\x02\x01")[2] == b"\x02\x01\x00"  # delete
    assert client.ask(5, 1, b"\x02\x01")[2] == bytes([2, 1, errno.ENOENT])


def test_log_block_errors(client: Client) -> None:
    assert create(client, 1, (0x07, 1)) == 0
    assert create(client, 1, (0x07, 1)) == errno.EEXIST
    assert create(client, 2, (0x07, 9)) == errno.ENOENT  # no such variable
    assert create(client, 3, (0x07, 0xFFFF)) == errno.ENOENT  # raw memory: not simulated
    assert create(client, 4, *[(0x07, 1)] * 7) == errno.E2BIG  # 28 bytes > 26
    assert client.ask(5, 1, b"\x03\x09\x01")[2] == bytes([3, 9, errno.ENOENT])  # start unknown block
    for b in range(5, 20):
        create(client, b, (0x01, 0))
    assert create(client, 20, (0x01, 0)) == errno.ENOMEM  # 16 blocks at most
    assert client.ask(5, 1, b"\x63")[2] == bytes([0x63, 0, errno.ENOEXEC])


def test_single_shot_log_block(client: Client) -> None:
    assert create(client, 7, (0x08, 1)) == 0  # gain fetched as FP16
    client.send(5, 1, b"\x03\x07\x00")  # period 0: send once
    got = [client.recv(), client.recv()]
    data = [r for r in got if r and r[1] == 2]
    assert len(data) == 1 and struct.unpack("<e", data[0][2][4:])[0] == 1.5


def test_params(client: Client, device: EchoDevice) -> None:
    _, _, info = client.ask(2, 0, b"\x03")
    assert struct.unpack("<BHI", info)[:2] == (3, 3)
    assert client.ask(2, 0, b"\x02\x00\x00")[2] == b"\x02\x00\x00\x09test\0limit\0"
    assert client.ask(2, 0, b"\x02\x02\x00")[2] == b"\x02\x02\x00\x48test\0version\0"  # 0x40: read-only
    assert client.ask(2, 1, b"\x00\x00")[2] == b"\x00\x00\x00" + struct.pack("<H", 300)
    assert client.ask(2, 2, b"\x00\x00" + struct.pack("<H", 450))[2] == b"\x00\x00" + struct.pack("<H", 450)
    assert device.limit == 450
    # A refused value is answered with the value in force.
    assert client.ask(2, 2, b"\x00\x00" + struct.pack("<H", 2000))[2] == b"\x00\x00" + struct.pack("<H", 450)
    assert client.ask(2, 2, b"\x02\x00\x09")[2] == b"\x02\x00\x07"  # read-only keeps its value
    assert client.ask(2, 1, b"\x09\x00")[2] == bytes([9, 0, errno.ENOENT])
    # Misc: set by name, default value, no persistence.
    assert client.ask(2, 3, b"\x00test\0gain\0\x06" + struct.pack("<f", 2.0))[2] == b"\x00test\0gain\0\x00"
    assert device.gain == 2.0
    assert client.ask(2, 3,
                      b"\x00test\0nope\0\x06" + bytes(4))[2] == bytes([0]) + b"test\0nope\0" + bytes([errno.ENOENT])
    assert client.ask(2, 3, b"\x06\x00\x00")[2] == b"\x06\x00\x00" + struct.pack("<H", 300)  # the start-up value
    assert client.ask(2, 3, b"\x03\x00\x00")[2] == bytes([3, 0, 0, errno.ENOENT])


def test_refuses_anything_but_loopback_and_a_taken_port(server: CrtpUdpServer) -> None:
    for host in ("0.0.0.0", "192.168.1.2", "::1", "example.com"):
        with pytest.raises(ServeError) as e:
            CrtpUdpServer(lambda r, t: None, host=host, port=0)
        assert "127.0.0.1" in str(e.value) and "\n" not in str(e.value)
    for port in (-1, 65536):
        with pytest.raises(ServeError, match="0..65535"):
            CrtpUdpServer(lambda r, t: None, port=port)
    with pytest.raises(ServeError, match=f"port {server.port} on 127.0.0.1 is already in use"):
        CrtpUdpServer(lambda r, t: None, port=server.port).start()


def test_variable_definitions_are_checked() -> None:
    with pytest.raises(ValueError, match="group.name"):
        LogVar("nodot", lambda: 0)
    with pytest.raises(ValueError, match="too long"):
        LogVar("a_rather_long_group.and_a_long_name", lambda: 0)
    with pytest.raises(ValueError, match="type 'double'"):
        ParamVar("a.b", lambda: 0, ctype="double")
    with pytest.raises(ValueError, match="defined twice"):
        CrtpUdpServer(lambda r, t: None, [LogVar("a.b", lambda: 0), LogVar("a.b", lambda: 1)], port=0)
    assert split_name("stabilizer.roll") == ("stabilizer", "roll")


def test_values_convert_like_c() -> None:
    assert pack_value("<B", 257) == b"\x01"
    assert pack_value("<b", 200) == struct.pack("<b", -56)
    assert pack_value("<H", 3.9) == struct.pack("<H", 3)
    assert pack_value("<i", -2.5) == struct.pack("<i", -2)
    assert pack_value("<I", float("nan")) == bytes(4)
    assert pack_value("<e", 1e6) == struct.pack("<e", float("inf"))


def test_toc_crc_changes_with_any_entry() -> None:
    a = Toc("log", [("a.b", 7), ("a.c", 7)]).crc
    assert Toc("log", [("a.b", 7), ("a.c", 7)]).crc == a  # stable: the cache key of a TOC
    assert Toc("log", [("a.b", 7), ("a.c", 6)]).crc != a
    assert Toc("log", [("a.c", 7), ("a.b", 7)]).crc != a
    assert Toc("param", [("a.b", 7), ("a.c", 7)]).crc != a  # cflib caches both kinds side by side


def test_handler_gets_wall_clock_time_and_tick_runs_first() -> None:
    seen: list[tuple[str, float]] = []

    def handler(req: bytes, now: float) -> bytes:
        seen.append(("handle", now))
        return b"ok"

    with CrtpUdpServer(handler, port=0, tick=lambda now: seen.append(("tick", now))) as s:
        c = Client(s.port)
        t0 = time.monotonic()
        assert c.ask(13, 2, b"x") == (13, 2, b"ok")
        t1 = time.monotonic()
        time.sleep(0.12)  # idle for more than the loop's 50 ms wait
        c.sock.close()
    handled = [i for i, (kind, _) in enumerate(seen) if kind == "handle"]
    assert len(handled) == 1 and handled[0] > 0 and seen[handled[0] - 1][0] == "tick"
    assert t0 <= seen[handled[0]][1] <= t1  # now_s is the server's clock (time.monotonic) on arrival
    assert sum(kind == "tick" for kind, _ in seen) >= 2  # it also ticks while idle
