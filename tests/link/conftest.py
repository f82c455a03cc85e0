"""Fixtures for the link tests: a CRTP server on an ephemeral loopback port with a small
plug-in, and transports that are always closed. Every wait in these tests is bounded."""
from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from uwbloc.link.cflib_link import CflibTransport
from uwbloc.sim.crtp_server import CrtpUdpServer
from uwbloc.sim.crtp_toc import LogVar, ParamVar


@dataclass
class EchoDevice:
    """A stand-in Crazyflie: replies b"R" + request, has a couple of log variables and params."""

    counter: int = 0
    gain: float = 1.5
    limit: int = 300
    calls: list[bytes] = field(default_factory=list)

    def handle(self, request: bytes, now_s: float) -> bytes | None:
        self.calls.append(request)
        if request == b"mute":
            return None
        return b"R" + request

    def set_limit(self, v: float) -> None:
        if v > 1000:
            raise ValueError("limit above 1000")
        self.limit = int(v)

    def log_vars(self) -> list[LogVar]:
        def tick() -> float:
            self.counter += 1
            return self.counter
        return [LogVar("test.counter", tick, "uint32_t"), LogVar("test.gain", lambda: self.gain),
                LogVar("stabilizer.roll", lambda: -2.5)]

    def params(self) -> list[ParamVar]:
        return [ParamVar("test.limit", lambda: self.limit, self.set_limit, "uint16_t"),
                ParamVar("test.gain", lambda: self.gain, lambda v: setattr(self, "gain", v)),
                ParamVar("test.version", lambda: 7, None, "uint8_t")]


@pytest.fixture
def device() -> EchoDevice:
    return EchoDevice()


@pytest.fixture
def server(device: EchoDevice) -> Iterator[CrtpUdpServer]:
    s = CrtpUdpServer(device.handle, device.log_vars(), device.params(), port=0).start()
    try:
        yield s
    finally:
        s.stop()


@pytest.fixture
def cache_dir(tmp_path: Path) -> Path:
    return tmp_path / "toc-cache"


@pytest.fixture
def transports(cache_dir: Path) -> Iterator[Callable[..., CflibTransport]]:
    """make(uri, **kw) -> a CflibTransport closed at the end of the test."""
    made: list[CflibTransport] = []

    def make(uri: str, **kw: object) -> CflibTransport:
        kw.setdefault("cache_dir", cache_dir)
        kw.setdefault("connect_timeout_s", 3.0)
        t = CflibTransport(uri, **kw)  # type: ignore[arg-type]
        made.append(t)
        return t

    yield make
    for t in made:
        t.close()


@pytest.fixture(autouse=True)
def no_thread_left_behind() -> Iterator[None]:
    """cflib starts non-daemon threads in places; a test that leaks one would hang pytest's exit."""
    before = set(threading.enumerate())
    yield
    leaked = [t for t in threading.enumerate() if t not in before and not t.daemon and t.is_alive()]
    for t in leaked:
        t.join(timeout=2.0)
    names = [t.name for t in leaked if t.is_alive()]
    assert not names, f"non-daemon threads left running: {names}"
