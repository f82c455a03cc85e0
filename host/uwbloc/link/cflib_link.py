"""Transports through cflib: the Crazyradio (`radio://`) and cflib's UDP driver (`udp://`).

One `CflibTransport` owns one cflib `Crazyflie` per connection. App-channel packets go out with
`cf.appchannel.send_packet` and come back through `cf.appchannel.packet_received` into a queue
that `request` reads. Each connection's state lives in a `_Connection`, so callbacks that a
dead connection fires late cannot disturb the next one.

Connection set-up is cflib's own (platform version, log TOC, memories, param TOC); it is made
fast by cflib's TOC cache: with a cache directory the TOCs are fetched once per firmware (the
cache key is the TOC's CRC) and later connections only ask for the CRCs.
`ReconnectingTransport` wraps any transport with `reconnect()` so that a daemon survives the
Crazyflie (or the simulator) going away and coming back.
"""
from __future__ import annotations

import logging
import os
import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .clock import MonotonicClock
from .transport import MAX_PACKET, Clock, LinkError, Transport
from .uri import RadioUri, UdpUri, check_uri, parse_radio_uri, parse_udp_uri

log = logging.getLogger("uwbloc.link")

#: Where TOCs are cached unless the caller says otherwise (None disables the cache).
DEFAULT_CACHE_DIR = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "uwbloc" / "cflib-toc"


class ReconnectStopped(LinkError):
    """ReconnectingTransport.stop_at came while the link was still being restored (the run's end)."""

    def __init__(self, message: str, reason: str) -> None:
        super().__init__(message)
        self.reason = reason  # the last attempt's error


class NoDongleError(LinkError):
    """No (usable) Crazyradio dongle: nothing to retry until one is plugged in or permitted."""


_LOST = object()  # queue sentinel: wakes a waiting request when the link drops

_drivers_lock = threading.Lock()


def _init_cflib_drivers() -> None:
    # cflib.crtp.init_drivers appends to a global driver list on every call: do it once.
    import cflib.crtp
    with _drivers_lock:
        if not cflib.crtp.CLASSES:
            cflib.crtp.init_drivers()
            # cflib logs every link error as a multi-line warning with a traceback; this module
            # reports the same events in one line on "uwbloc.link". Unless someone configured
            # cflib's logger, keep only its errors.
            cflib_log = logging.getLogger("cflib")
            if cflib_log.level == logging.NOTSET:
                cflib_log.setLevel(logging.ERROR)


def one_line(message: str) -> str:
    """cflib's error texts carry tracebacks and line breaks; keep the lines that say what happened."""
    keep: list[str] = []
    for line in str(message).splitlines():
        line = line.strip()
        if not line:
            if keep:
                break  # a blank line separates cflib's message from its traceback
            continue
        if line.startswith("Traceback"):
            break
        keep.append(line.removeprefix("Exception:").strip())
    return ": ".join(k for k in keep if k) or "unknown error"


def check_dongle(uri: RadioUri) -> None:
    """Fail fast and clearly when the dongle the URI names is absent or not accessible.

    cflib would say "Couldn't load link driver: Cannot find a Crazyradio Dongle" with a traceback;
    this asks libusb first (a few ms) and explains what to do."""
    try:
        from cflib.drivers import crazyradio
        serials = crazyradio.get_serials()
    except Exception as e:  # pyusb raises several types: no backend, access denied, no langid
        text = one_line(str(e))
        if "langid" in text.lower() or "access" in text.lower() or "permission" in text.lower():
            raise NoDongleError(f"a Crazyradio is plugged in but not accessible ({text}); install the udev "
                                "rules (see docs/radio.md) and re-plug the dongle") from None
        raise NoDongleError(f"cannot look for a Crazyradio: USB access failed ({text})") from None
    if not serials:
        raise NoDongleError("no Crazyradio found (is the dongle plugged in? on Linux, are the udev rules "
                            "installed? see docs/radio.md)")
    if isinstance(uri.dongle, int) and uri.dongle >= len(serials):
        raise NoDongleError(f"Crazyradio #{uri.dongle} not found: {len(serials)} dongle(s) plugged in "
                            f"(use radio://0/... for the first)")
    if isinstance(uri.dongle, str) and uri.dongle not in serials:
        raise NoDongleError(f"no Crazyradio with serial {uri.dongle}; plugged in: {', '.join(serials)}")


@dataclass
class LinkStats:
    requests: int = 0
    replies: int = 0
    timeouts: int = 0
    stale_dropped: int = 0   # replies that arrived after their request had timed out
    rejected: int = 0        # packets `accept` turned down while waiting
    connects: int = 0


@dataclass
class _Connection:
    cf: Any                                  # cflib.crazyflie.Crazyflie
    uri: str
    driver: Any = None                       # cflib's link driver, kept for a quick shutdown
    inbox: queue.Queue[Any] = field(default_factory=queue.Queue)
    settled: threading.Event = field(default_factory=threading.Event)  # connected, or failed
    failed: str | None = None
    lost: str | None = None
    last_rx: float = 0.0
    waiting_since: float | None = None       # first send not followed by any received packet

    # cflib calls these from its threads; they must never raise (a raising callback stops
    # cflib's later callbacks for the same event).
    def on_app(self, data: bytearray) -> None:
        self.inbox.put(bytes(data))

    def on_any(self, _pk: object) -> None:
        self.last_rx = time.monotonic()
        self.waiting_since = None

    def on_connected(self, _uri: str) -> None:
        self.settled.set()

    def on_failed(self, _uri: str, msg: str) -> None:
        self.failed = one_line(msg)
        self.settled.set()

    def on_lost(self, _uri: str, msg: str) -> None:
        self.lost = one_line(msg)
        self.inbox.put(_LOST)


class CflibTransport(Transport):
    """The app channel of a Crazyflie through cflib (`radio://...` or `udp://host:port`)."""

    def __init__(self, uri: str, *, connect_timeout_s: float = 5.0,
                 cache_dir: str | Path | None = DEFAULT_CACHE_DIR,
                 silence_timeout_s: float | None = None, latency_pings: bool = False) -> None:
        """connect_timeout_s bounds open() and reconnect(). cache_dir holds cflib's TOC cache
        (None: fetch the TOCs on every connection). silence_timeout_s: the link counts as lost when
        requests went unanswered and nothing at all was received for that long; default 2 s for udp
        (UDP has no link-level acks; a crashed simulator is otherwise only noticed when ICMP says
        so) and off for radio (the radio driver declares loss itself after 100 unacked packets).
        latency_pings keeps cflib's 10 Hz latency pings (a non-daemon thread, off by default)."""
        check_uri(uri)
        self.uri = uri
        self._parsed: RadioUri | UdpUri = \
            parse_radio_uri(uri) if uri.lower().startswith("radio") else parse_udp_uri(uri)
        if connect_timeout_s <= 0:
            raise ValueError("connect_timeout_s must be positive")
        self.connect_timeout_s = connect_timeout_s
        self.cache_dir = Path(cache_dir) if cache_dir is not None else None
        if silence_timeout_s is None and isinstance(self._parsed, UdpUri):
            silence_timeout_s = 2.0
        self.silence_timeout_s = silence_timeout_s
        self.latency_pings = latency_pings
        self.stats = LinkStats()
        #: Seconds the latest successful open/reconnect took, up to cflib's "connected" (TOCs known).
        self.connect_time_s: float | None = None
        self._conn: _Connection | None = None
        self._lock = threading.RLock()
        self._clock = MonotonicClock()

    @property
    def clock(self) -> Clock:
        return self._clock

    @property
    def is_open(self) -> bool:
        c = self._conn
        return c is not None and c.lost is None

    @property
    def crazyflie(self) -> Any:
        """The cflib Crazyflie of the current connection (for its log and param services)."""
        if self._conn is None:
            raise LinkError(f"{self.uri}: not connected")
        return self._conn.cf

    def send_external_position(self, position: tuple[float, float, float]) -> None:
        # cflib's own extpos: the localization port's packet the firmware's estimator takes
        self._alive().cf.extpos.send_extpos(*position)

    # --- connection

    def open(self) -> None:
        with self._lock:
            if self._conn is not None and self._conn.lost is None:
                return  # already open: open() is idempotent, so `with` on an opened transport works
            self._drop()
            self._connect(self.connect_timeout_s)

    def reconnect(self, timeout_s: float | None = None) -> None:
        """Drop the current connection (if any) and connect again; raises LinkError on failure."""
        with self._lock:
            self._drop()
            self._connect(min(self.connect_timeout_s, timeout_s) if timeout_s else self.connect_timeout_s)

    def close(self) -> None:
        with self._lock:
            self._drop()

    def _connect(self, timeout_s: float) -> None:
        _init_cflib_drivers()
        if isinstance(self._parsed, RadioUri):
            check_dongle(self._parsed)
        from cflib.crazyflie import Crazyflie

        cache = str(self.cache_dir) if self.cache_dir is not None else None
        if self.cache_dir is not None:
            self.cache_dir.mkdir(parents=True, exist_ok=True)
        cf = Crazyflie(rw_cache=cache)
        if not self.latency_pings:
            # cflib starts a non-daemon 10 Hz ping thread on every connection; it keeps the
            # interpreter alive if a link is never closed and costs link time we do not need.
            cf.link_statistics.start = lambda: None
        c = _Connection(cf, self._parsed.cflib_uri())
        cf.appchannel.packet_received.add_callback(c.on_app)
        cf.packet_received.add_callback(c.on_any)
        cf.connected.add_callback(c.on_connected)
        cf.connection_failed.add_callback(c.on_failed)
        cf.connection_lost.add_callback(c.on_lost)
        t0 = time.monotonic()
        cf.open_link(c.uri)
        c.driver = cf.link
        done = c.settled.wait(timeout_s)
        elapsed = time.monotonic() - t0
        if not done or c.failed is not None or c.lost is not None:
            _shutdown_soon(cf, c.driver)
            raise self._explain_failure(c, done, elapsed)
        c.last_rx = time.monotonic()
        self._conn = c
        self.connect_time_s = elapsed
        self.stats.connects += 1
        log.info("connected to %s in %.0f ms", self.uri, elapsed * 1e3)

    def _explain_failure(self, c: _Connection, done: bool, elapsed: float) -> LinkError:
        where = self.uri
        if isinstance(self._parsed, UdpUri):
            hint = f"is `uwbloc sim --serve-udp {self._parsed.port}` running?"
        else:
            p = self._parsed
            hint = (f"is the Crazyflie on, on channel {p.channel} at {p.datarate} with address "
                    f"{p.address:010X}?")
        if not done:
            return LinkError(f"{where}: no connection within {elapsed:.1f} s ({hint})")
        reason = c.failed or c.lost or "unknown error"
        low = reason.lower()
        if "refused" in low:
            return LinkError(f"{where}: connection refused, nothing listens on that port ({hint})")
        if isinstance(self._parsed, UdpUri) and ("name or service not known" in low or "name resolution" in low
                                                 or "nodename nor servname" in low):
            return LinkError(f"{where}: host {self._parsed.host!r} not found (a typo in the URI, or no network?)")
        if "too many packets lost" in low:
            return LinkError(f"{where}: no answer from the Crazyflie ({hint})")
        if "cannot find" in low and "crazyradio" in low:  # unplugged since check_dongle looked
            return NoDongleError(f"{where}: no Crazyradio found (is the dongle plugged in? see docs/radio.md)")
        return LinkError(f"{where}: connection failed: {reason}")

    def _drop(self) -> None:
        c, self._conn = self._conn, None
        if c is None:
            return
        if c.lost is None:
            _shutdown(c.cf, c.driver)
        else:
            _shutdown_soon(c.cf, c.driver)

    def _alive(self) -> _Connection:
        c = self._conn
        if c is None:
            raise LinkError(f"{self.uri}: not connected")
        if c.lost is not None:
            raise LinkError(f"{self.uri}: link lost: {c.lost}")
        return c

    # --- the app channel

    def request(self, packet: bytes, timeout_s: float,
                accept: Callable[[bytes], bool] | None = None) -> bytes | None:
        if len(packet) > MAX_PACKET:
            raise ValueError(f"app-channel packet of {len(packet)} bytes exceeds {MAX_PACKET}")
        with self._lock:
            c = self._alive()
            self.stats.requests += 1
            while True:  # replies to earlier, timed-out requests are not replies to this one
                try:
                    item = c.inbox.get_nowait()
                except queue.Empty:
                    break
                if item is _LOST:
                    raise LinkError(f"{self.uri}: link lost: {c.lost}")
                self.stats.stale_dropped += 1
            now = time.monotonic()
            if c.waiting_since is None:
                c.waiting_since = now
            c.cf.appchannel.send_packet(bytes(packet))
            deadline = now + timeout_s
            while True:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    break
                try:
                    item = c.inbox.get(timeout=remaining)
                except queue.Empty:
                    break
                if not isinstance(item, bytes):  # the _LOST sentinel
                    raise LinkError(f"{self.uri}: link lost: {c.lost}")
                if accept is None or accept(item):
                    self.stats.replies += 1
                    return item
                self.stats.rejected += 1
            self.stats.timeouts += 1
            if c.lost is not None:
                raise LinkError(f"{self.uri}: link lost: {c.lost}")
            since = c.waiting_since
            if self.silence_timeout_s is not None and since is not None \
                    and time.monotonic() - since > self.silence_timeout_s:
                c.lost = f"no packet from the Crazyflie for {time.monotonic() - since:.1f} s"
                raise LinkError(f"{self.uri}: link lost: {c.lost}")
            return None


def _shutdown(cf: Any, driver: Any = None) -> None:
    """Close a cflib Crazyflie without waiting a second for its threads.

    close_link joins two threads that each sleep up to 1 s before they look at their stop flags:
    the incoming-packet thread (in the driver's receive queue) and the udp driver's receive
    thread (in recv with a 1 s timeout). Raise both flags first, then wake the first with a None
    in its queue and the second with a link echo, which any Crazyflie answers at once.
    driver: the link driver as opened; after a link error cflib has already dropped it (cf.link is
    None) while the incoming thread still waits on its queue."""
    try:
        cf.incoming.stop()
        link = cf.link
        inq = getattr(link if link is not None else driver, "in_queue", None)
        if inq is not None:
            inq.put(None)  # receive_packet returns None; the thread then sees its stop flag
        if link is not None:
            rx = getattr(link, "_thread", None)
            if rx is not None and hasattr(rx, "_sp") and getattr(link, "get_name", lambda: "")() == "udp":
                rx._sp = True  # cflib's udp receive thread's stop flag, checked after each recv
                from cflib.crtp.crtpstack import CRTPPacket
                link.send_packet(CRTPPacket(0xF0))  # link port 15, echo channel: answered at once
                # Let the receive thread take the echo (or the ICMP refusal of a vanished server)
                # itself: if close_link's own sends consumed the socket error first, the thread
                # would sleep out its recv timeout.
                rx.join(timeout=0.1)
    except Exception as e:  # only speeds closing up; close_link below still closes
        log.debug("preparing to close the cflib link: %s", e)
    try:
        cf.close_link()
    except Exception as e:  # closing must not fail the caller; the link is gone either way
        log.debug("closing cflib link: %s", e)


def _shutdown_soon(cf: Any, driver: Any) -> None:
    """Close a failed or lost connection in the background: cflib may have dropped its driver
    before we could keep a reference (a refusal can arrive while open_link is still running),
    and then its incoming thread needs up to a second to notice. Retries should not wait for it."""
    threading.Thread(target=_shutdown, args=(cf, driver), name="cflib-close", daemon=True).start()


# --- surviving a lost link


@dataclass(frozen=True)
class LinkEvent:
    kind: str            # "lost", "attempt_failed", "restored", "gave_up"
    attempt: int         # attempts in this outage so far
    elapsed_s: float     # since the outage began
    message: str


@dataclass
class ReconnectStats:
    outages: int = 0
    attempts: int = 0
    restored: int = 0
    last_outage_s: float | None = None


class ReconnectingTransport(Transport):
    """A transport that, when its link is lost, reconnects with backoff until retry_for_s has
    passed, then resends the request that failed. Only when the deadline passes does request()
    raise LinkError (naming the attempts), so a poller survives a simulator restart or a Crazyflie
    reboot. retry_for_s=None retries forever."""

    def __init__(self, inner: Transport, *, retry_for_s: float | None = 30.0,
                 backoff_s: tuple[float, float] = (0.05, 1.0), retry_open: bool = False,
                 on_event: Callable[[LinkEvent], None] | None = None) -> None:
        reconnect = getattr(inner, "reconnect", None)
        if not callable(reconnect):
            raise TypeError(f"{type(inner).__name__} has no reconnect(); it cannot be wrapped")
        self._reconnect: Callable[..., None] = reconnect
        self.inner = inner
        self.uri = inner.uri
        self.retry_for_s = retry_for_s
        self.backoff_s = backoff_s
        self.retry_open = retry_open
        self.on_event = on_event
        self.stats = ReconnectStats()
        #: time.monotonic() after which no reconnection is tried (a run's --duration ends there)
        self.stop_at: float | None = None

    @property
    def clock(self) -> Clock:
        return self.inner.clock

    @property
    def restored_connections(self) -> int:
        return self.stats.restored

    @property
    def connect_time_s(self) -> float | None:
        """The inner transport's latest connection time, if it measures one."""
        return getattr(self.inner, "connect_time_s", None)

    def open(self) -> None:
        if not self.retry_open:
            self.inner.open()
            return
        try:
            self.inner.open()
        except NoDongleError:
            raise  # plugging a dongle in is the user's job; say so at once
        except LinkError as e:
            self._recover(str(e))

    def close(self) -> None:
        self.inner.close()

    def request(self, packet: bytes, timeout_s: float,
                accept: Callable[[bytes], bool] | None = None) -> bytes | None:
        try:
            return self.inner.request(packet, timeout_s, accept)
        except LinkError as e:
            self._recover(str(e))
        return self.inner.request(packet, timeout_s, accept)

    def send_external_position(self, position: tuple[float, float, float]) -> None:
        self.inner.send_external_position(position)  # a lost link is the next request's to recover

    def _emit(self, kind: str, attempt: int, t0: float, message: str) -> None:
        ev = LinkEvent(kind, attempt, time.monotonic() - t0, message)
        (log.warning if kind in ("lost", "gave_up") else log.info)("%s: %s (attempt %d, %.1f s): %s",
                                                                  self.uri, kind, attempt, ev.elapsed_s, message)
        if self.on_event is not None:
            self.on_event(ev)

    def _recover(self, reason: str) -> None:
        """Reconnect until it works or the deadline passes (then raise LinkError)."""
        t0 = time.monotonic()
        self.stats.outages += 1
        self._emit("lost", 0, t0, reason)
        delay, max_delay = self.backoff_s
        attempt = 0
        last = reason
        while True:
            now = time.monotonic()
            ends = [t for t in (None if self.retry_for_s is None else t0 + self.retry_for_s, self.stop_at)
                    if t is not None]
            remaining = min(ends) - now if ends else None
            if remaining is not None and remaining <= 0:
                self.stats.last_outage_s = now - t0
                self._emit("gave_up", attempt, t0, last)
                last = last.removeprefix(self.uri + ": ")
                if self.stop_at is not None and min(ends) == self.stop_at:
                    raise ReconnectStopped(f"{self.uri}: link lost {now - t0:.1f} s before the end of the run and "
                                           f"not restored ({attempt} attempt(s)): {last}", last)
                raise LinkError(f"{self.uri}: link lost and not restored after {attempt} attempt(s) in "
                                f"{now - t0:.1f} s: {last}")
            attempt += 1
            self.stats.attempts += 1
            try:
                self._reconnect(timeout_s=remaining)
            except LinkError as e:
                last = str(e)
                self._emit("attempt_failed", attempt, t0, last)
                pause = delay
                if remaining is not None:  # never sleep past the deadline
                    pause = min(delay, max(0.0, remaining - (time.monotonic() - now)))
                time.sleep(pause)
                delay = min(delay * 2, max_delay)
                continue
            self.stats.restored += 1
            self.stats.last_outage_s = time.monotonic() - t0
            self._emit("restored", attempt, t0, f"reconnected in {self.stats.last_outage_s:.2f} s")
            return
