"""The transport interface: one app-channel packet out, one back.

Every link to a Crazyflie (the in-process simulator `sim://`, the Crazyradio `radio://` and
cflib's UDP driver `udp://`, both through cflib) implements `Transport`, so the poller and the
rest of the host pipeline never know which one they talk to.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from types import TracebackType
from typing import Protocol

from uwbloc.protocol import LINKS

#: At most this many data bytes fit one CRTP packet (the header byte not counted): the spec's app link.
MAX_PACKET = LINKS["app"].max_size


class LinkError(Exception):
    """The link is down or cannot be opened; the message says why in one line."""


class Clock(Protocol):
    """Time as the poller sees it: wall-clock monotonic time for a real link, simulated time
    for the simulator (where sleeping advances the simulation)."""

    def now(self) -> float: ...

    def sleep_until(self, t: float) -> None: ...


class Transport(ABC):
    uri: str

    @abstractmethod
    def open(self) -> None:
        """Connect; raises LinkError with a one-line reason (no dongle, refused, ...)."""

    @abstractmethod
    def close(self) -> None: ...

    @abstractmethod
    def request(self, packet: bytes, timeout_s: float,
                accept: Callable[[bytes], bool] | None = None) -> bytes | None:
        """Send one app-channel packet (<= MAX_PACKET bytes) and return the first packet received after
        it for which `accept` is true (any packet when accept is None), or None when none came
        within timeout_s. Raises LinkError when the link is lost."""

    @property
    @abstractmethod
    def clock(self) -> Clock:
        """The clock this link lives in."""

    def send_external_position(self, position: tuple[float, float, float]) -> None:
        """Hand a position (m, the room's frame) to the Crazyflie's onboard estimator, as cflib's
        extpos does, without waiting for an answer. Raises LinkError where the link cannot."""
        raise LinkError(f"{self.uri}: this link cannot send an external position")

    @property
    def restored_connections(self) -> int:
        """How many times the link came back after it was lost (0 for a link that never does)."""
        return 0

    def __enter__(self) -> Transport:
        self.open()
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
