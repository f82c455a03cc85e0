"""Link URIs: `radio://` (a Crazyradio dongle) and `udp://` (cflib's UDP driver, e.g. to
`uwbloc sim --serve-udp`), both opened by `CflibTransport`.

URIs are checked here, before cflib sees them, because cflib reports a malformed URI late and
vaguely ("No driver found or malformed URI") or not at all (it pads short radio addresses).
"""
from __future__ import annotations

import ipaddress
import re
from dataclasses import dataclass
from urllib.parse import parse_qs, urlsplit

from .transport import LinkError

#: Crazyradio channels: 2400 MHz + channel MHz, 0..125.
MAX_RADIO_CHANNEL = 125
DATARATES = ("250K", "1M", "2M")
DEFAULT_RADIO_CHANNEL = 80
DEFAULT_DATARATE = "2M"
DEFAULT_ADDRESS = 0xE7E7E7E7E7
#: cflib's udp driver scans these ports for simulators; `uwbloc sim --serve-udp` defaults to the first.
DEFAULT_UDP_PORT = 19850


class UriError(LinkError, ValueError):
    """A link URI is malformed or names nothing we can open; the message says what, in one line.
    A LinkError (the link cannot be opened) and a ValueError (bad input), for either kind of caller."""


@dataclass(frozen=True)
class RadioUri:
    """radio://<dongle>/<channel>/<datarate>/<address>[?rate_limit=N]"""

    dongle: int | str   # index among the plugged-in dongles, or a dongle's serial number
    channel: int
    datarate: str
    address: int        # 40-bit radio address
    rate_limit: int | None = None

    def cflib_uri(self) -> str:
        q = f"?rate_limit={self.rate_limit}" if self.rate_limit is not None else ""
        return f"radio://{self.dongle}/{self.channel}/{self.datarate}/{self.address:010X}{q}"


@dataclass(frozen=True)
class UdpUri:
    """udp://<host>:<port>"""

    host: str
    port: int

    def cflib_uri(self) -> str:
        return f"udp://{self.host}:{self.port}"


def _scheme(uri: str) -> str:
    m = re.match(r"^([A-Za-z][A-Za-z0-9+.-]*)://", uri)
    if not m:
        raise UriError(f"link URI {uri!r} has no scheme: expected e.g. radio://0/80/2M/E7E7E7E7E7, "
                       f"udp://127.0.0.1:{DEFAULT_UDP_PORT} or sim://")
    return m.group(1).lower()


def parse_radio_uri(uri: str) -> RadioUri:
    parts = urlsplit(uri)
    if parts.scheme.lower() != "radio":
        raise UriError(f"{uri!r} is not a radio:// URI")
    dongle_text = parts.netloc
    if not dongle_text:
        raise UriError(f"{uri!r}: missing dongle number after radio:// (e.g. radio://0/80/2M/E7E7E7E7E7)")
    dongle: int | str
    if dongle_text.isdigit() and len(dongle_text) < 10:  # cflib's rule: short numbers are indices
        dongle = int(dongle_text)
    elif re.fullmatch(r"[0-9A-Fa-f]{10,}", dongle_text):
        dongle = dongle_text.upper()
    else:
        raise UriError(f"{uri!r}: dongle {dongle_text!r} is neither an index (0, 1, ...) nor a serial number")
    path = [p for p in parts.path.split("/") if p] if parts.path else []
    if len(path) > 3:
        raise UriError(f"{uri!r}: too many path parts; expected radio://<dongle>/<channel>/<datarate>/<address>")
    channel = DEFAULT_RADIO_CHANNEL
    if len(path) >= 1:
        if not path[0].isdigit() or int(path[0]) > MAX_RADIO_CHANNEL:
            raise UriError(f"{uri!r}: radio channel {path[0]!r} is not a number 0..{MAX_RADIO_CHANNEL}")
        channel = int(path[0])
    datarate = DEFAULT_DATARATE
    if len(path) >= 2:
        datarate = path[1].upper()
        if datarate not in DATARATES:
            raise UriError(f"{uri!r}: data rate {path[1]!r} is not one of {', '.join(DATARATES)}")
    address = DEFAULT_ADDRESS
    if len(path) >= 3:
        if not re.fullmatch(r"[0-9A-Fa-f]{1,10}", path[2]):
            raise UriError(f"{uri!r}: radio address {path[2]!r} is not 1..10 hex digits (e.g. E7E7E7E7E7)")
        address = int(path[2], 16)
    rate_limit = None
    query = parse_qs(parts.query, keep_blank_values=True)
    for key, values in query.items():
        if key != "rate_limit":
            raise UriError(f"{uri!r}: unknown option {key!r} (only rate_limit is known)")
        if len(values) != 1 or not values[0].isdigit() or int(values[0]) == 0:
            raise UriError(f"{uri!r}: rate_limit must be a positive number of packets per second")
        rate_limit = int(values[0])
    return RadioUri(dongle, channel, datarate, address, rate_limit)


def parse_udp_uri(uri: str) -> UdpUri:
    parts = urlsplit(uri)
    if parts.scheme.lower() != "udp":
        raise UriError(f"{uri!r} is not a udp:// URI")
    if parts.path not in ("", "/") or parts.query or parts.fragment:
        raise UriError(f"{uri!r}: expected udp://<host>:<port> and nothing after it")
    host = parts.hostname
    if not host:
        raise UriError(f"{uri!r}: missing host (e.g. udp://127.0.0.1:{DEFAULT_UDP_PORT})")
    try:
        port = parts.port
    except ValueError:
        raise UriError(f"{uri!r}: port is not a number 1..65535") from None
    if port is None:
        raise UriError(f"{uri!r}: missing port (e.g. udp://{host}:{DEFAULT_UDP_PORT})")
    if not 1 <= port <= 65535:
        raise UriError(f"{uri!r}: port {port} is not in 1..65535")
    try:
        ipaddress.ip_address(host)
    except ValueError:
        if not re.fullmatch(r"[A-Za-z0-9]([A-Za-z0-9-]*[A-Za-z0-9])?(\.[A-Za-z0-9]([A-Za-z0-9-]*[A-Za-z0-9])?)*", host):
            raise UriError(f"{uri!r}: {host!r} is not a host name or IP address") from None
    return UdpUri(host, port)


def check_uri(uri: str) -> str:
    """Check a radio:// or udp:// URI fully; returns its scheme."""
    scheme = _scheme(uri)
    if scheme == "radio":
        parse_radio_uri(uri)
    elif scheme == "udp":
        parse_udp_uri(uri)
    else:
        raise UriError(f"unknown link scheme {scheme}:// in {uri!r}; known: radio://, udp://")
    return scheme
