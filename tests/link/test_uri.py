"""Link URIs: what parses, what is refused (one line naming the problem), what transport they make."""
from __future__ import annotations

import pytest

from uwbloc.link import uri as uri_mod
from uwbloc.link.cflib_link import CflibTransport
from uwbloc.link.uri import RadioUri, UdpUri, UriError, check_uri, parse_radio_uri, parse_udp_uri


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
    ("sim://", "known: radio://, udp://"),
])
def test_bad_uris_say_what_is_wrong_in_one_line(bad: str, words: str) -> None:
    with pytest.raises(UriError) as e:
        CflibTransport(bad)
    msg = str(e.value)
    assert words in msg and "\n" not in msg
    assert isinstance(e.value, ValueError)  # the CLI maps ValueErrors to exit code 2


def test_cflib_schemes_make_cflib_transports_without_connecting() -> None:
    t = CflibTransport("udp://127.0.0.1:19850", connect_timeout_s=1.0)
    assert not t.is_open and check_uri(t.uri) == "udp"
    assert not CflibTransport("radio://0/80/2M/E7E7E7E7E7").is_open
    assert uri_mod.DEFAULT_UDP_PORT == 19850  # what cflib's udp scan probes first
