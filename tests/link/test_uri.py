"""Link URIs: what parses, what is refused (one line naming the problem), and the scheme registry."""
from __future__ import annotations

from collections.abc import Callable

import pytest

from uwbloc.link import uri as uri_mod
from uwbloc.link.cflib_link import CflibTransport
from uwbloc.link.clock import MonotonicClock
from uwbloc.link.transport import Clock, Transport
from uwbloc.link.uri import (RadioUri, UdpUri, UriError, check_uri, make_transport, open_transport,
                             parse_radio_uri, parse_udp_uri, register_scheme, registered_schemes,
                             unregister_scheme)


def test_radio_uris() -> None:
    assert parse_radio_uri("radio://0/80/2M/E7E7E7E7E7") == RadioUri(0, 80, "2M", 0xE7E7E7E7E7)
    assert parse_radio_uri("radio://1/0/250k/1") == RadioUri(1, 0, "250K", 1)
    assert parse_radio_uri("radio://0") == RadioUri(0, 80, "2M", 0xE7E7E7E7E7)
    assert parse_radio_uri("radio://0/125/1M/E7E7E7E701?rate_limit=100").rate_limit == 100
    assert parse_radio_uri("radio://0123456789AB/80").dongle == "0123456789AB"
    # What cflib is handed: every part spelled out, the address padded to 10 digits.
    assert parse_radio_uri("radio://0/80/2M/E701").cflib_uri() == "radio://0/80/2M/000000E701"


def test_udp_uris() -> None:
    assert parse_udp_uri("udp://127.0.0.1:19850") == UdpUri("127.0.0.1", 19850)
    assert parse_udp_uri("udp://localhost:1/") == UdpUri("localhost", 1)
    assert parse_udp_uri("UDP://sim-host.lan:65535").cflib_uri() == "udp://sim-host.lan:65535"


@pytest.mark.parametrize("bad, words", [
    ("radio://0/126/2M", "channel '126'"),
    ("radio://0/-1", "channel '-1'"),
    ("radio://0/80/3M", "data rate '3M'"),
    ("radio://0/80/2M/E7E7E7E7E7E7", "radio address"),
    ("radio://0/80/2M/XYZ", "radio address 'XYZ'"),
    ("radio://0/80/2M/E7/extra", "too many path parts"),
    ("radio:///80", "missing dongle"),
    ("radio://dongle/80", "dongle 'dongle'"),
    ("radio://0/80?rate_limit=fast", "rate_limit"),
    ("radio://0/80?power=high", "unknown option 'power'"),
    ("udp://127.0.0.1", "missing port"),
    ("udp://127.0.0.1:0", "port 0"),
    ("udp://127.0.0.1:99999", "port"),
    ("udp://127.0.0.1:abc", "port"),
    ("udp://:19850", "missing host"),
    ("udp://127.0.0.1:19850/path", "nothing after it"),
    ("udp://bad_host!:19850", "not a host name"),
    ("localhost:19850", "has no scheme"),
    ("", "has no scheme"),
    ("tcp://127.0.0.1:1", "unknown link scheme tcp://"),
])
def test_bad_uris_say_what_is_wrong_in_one_line(bad: str, words: str) -> None:
    with pytest.raises(UriError) as e:
        make_transport(bad)
    msg = str(e.value)
    assert words in msg and "\n" not in msg
    assert isinstance(e.value, ValueError)  # the CLI maps ValueErrors to exit code 2


class FakeTransport(Transport):
    def __init__(self, uri: str, **kw: object) -> None:
        self.uri, self.kw, self.opened = uri, kw, 0

    def open(self) -> None:
        self.opened += 1

    def close(self) -> None:
        pass

    def request(self, packet: bytes, timeout_s: float,
                accept: Callable[[bytes], bool] | None = None) -> bytes | None:
        return packet

    @property
    def clock(self) -> Clock:
        return MonotonicClock()


def test_registered_scheme_gets_the_uri_and_options() -> None:
    register_scheme("sim", FakeTransport)
    try:
        assert "sim" in registered_schemes()
        t = make_transport("sim://arena?seed=3", seed=3)
        assert isinstance(t, FakeTransport) and t.uri == "sim://arena?seed=3" and t.kw == {"seed": 3}
        assert t.opened == 0  # make_transport does not open
        t2 = open_transport("SIM://", speed=2.0)
        assert isinstance(t2, FakeTransport) and t2.opened == 1
        assert check_uri("sim://anything") == "sim"
    finally:
        unregister_scheme("sim")
    with pytest.raises(UriError, match="unknown link scheme sim://"):
        make_transport("sim://")


def test_builtin_schemes_cannot_be_replaced() -> None:
    with pytest.raises(ValueError, match="built in"):
        register_scheme("udp", FakeTransport)
    with pytest.raises(ValueError, match="invalid URI scheme"):
        register_scheme("9x", FakeTransport)


def test_cflib_schemes_make_cflib_transports_without_connecting() -> None:
    t = make_transport("udp://127.0.0.1:19850", connect_timeout_s=1.0)
    assert isinstance(t, CflibTransport) and not t.is_open
    assert isinstance(make_transport("radio://0/80/2M/E7E7E7E7E7"), CflibTransport)
    assert uri_mod.DEFAULT_UDP_PORT == 19850  # what cflib's udp scan probes first
