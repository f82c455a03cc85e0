"""The classroom's one door to Eclipse Zenoh: publish, subscribe, serve, query, presence.

Nothing else in uwbloc imports zenoh. The teacher opens a `Bus` in router mode (Zenoh runs the
router in-process, no zenohd needed); stations and controllers open one in client mode connected
to the teacher's endpoint: the router relays everything between its clients (Zenoh peers would
expect to reach each other directly). A client waits for its router when it opens (`open_wait_s`)
and, once connected, reconnects by itself when the router restarts. Multicast scouting and
gossip are off unless asked for, so nothing leaves the endpoints given.

Who may publish what is enforced by the router: `station_acl` builds Zenoh's access control
(user/password authentication plus per-user rules) so an authenticated station may put, declare
presence or serve only under its own key prefix, and everybody may read. Payloads are bytes here;
their encoding is `schema.py`'s business.
"""
from __future__ import annotations

import json
import logging
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeVar

import zenoh
import zenoh.ext as zext

from . import keys

log = logging.getLogger("uwbloc.classroom.bus")

MODES = ("router", "peer", "client")
#: A client that finds no router tries again this often (and says so once).
OPEN_RETRY_S = 0.5
#: A router refusing a wrong key looks like no router at all: after this long the wait says so.
NOT_YET_S = 10.0
#: The teacher's default endpoint (Zenoh's registered port).
DEFAULT_PORT = 7447
#: A link silent for this long is dead: a vanished station's presence ends within it.
DEFAULT_LEASE_MS = 600


class BusError(Exception):
    """The bus cannot be opened or used; the message says why in one line."""


@dataclass(frozen=True)
class BusConfig:
    mode: str = "client"
    listen: tuple[str, ...] = ()            # endpoints to listen on, e.g. tcp/0.0.0.0:7447
    connect: tuple[str, ...] = ()           # endpoints to connect to, e.g. tcp/192.168.1.10:7447
    scouting: bool = False                  # multicast scouting (off: only the endpoints given)
    user: str | None = None                 # user/password authentication towards the router
    password: str | None = None
    dictionary_file: str | None = None      # router: the users it accepts ("user:password" lines)
    access_control: dict[str, Any] | None = None  # router: Zenoh's access_control section
    lease_ms: int = DEFAULT_LEASE_MS
    open_wait_s: float | None = 0.0         # client: keep trying to reach the router this long (None: forever)

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise BusError(f"bus mode {self.mode!r} is not one of {', '.join(MODES)}")
        for ep in (*self.listen, *self.connect):
            check_endpoint(ep)

    def zenoh_config(self) -> zenoh.Config:
        c = zenoh.Config()
        entries: dict[str, Any] = {
            "mode": self.mode,
            "listen/endpoints": list(self.listen),
            "connect/endpoints": list(self.connect),
            "scouting/multicast/enabled": self.scouting,
            "scouting/gossip/enabled": self.scouting,
            "transport/link/tx/lease": self.lease_ms,
            "transport/link/tx/keep_alive": 4,
            # Poses go out one by one (express) at high priority; Zenoh's default queue of two
            # batches drops a pose when the sending thread is held up for a few milliseconds on a
            # busy machine. A deeper queue, and waiting up to 50 ms for room, loses none.
            "transport/link/tx/queue/size/real_time": 16,
            "transport/link/tx/queue/size/data": 8,
            "transport/link/tx/queue/congestion_control/drop/wait_before_drop": 50_000,
            # retry a lost or absent router quickly: a restarted teacher is found within ~0.5 s
            "connect/retry": {"period_init_ms": 100, "period_max_ms": 500, "period_increase_factor": 2},
        }
        if self.user is not None:
            entries["transport/auth/usrpwd/user"] = self.user
            entries["transport/auth/usrpwd/password"] = self.password or ""
        if self.dictionary_file is not None:
            entries["transport/auth/usrpwd/dictionary_file"] = self.dictionary_file
        if self.access_control is not None:
            entries["access_control"] = self.access_control
        for k, v in entries.items():
            c.insert_json5(k, json.dumps(v))
        return c


def check_endpoint(ep: str) -> str:
    """`tcp/HOST:PORT` (or udp/, quic/, tls/): the one form the classroom's flags take."""
    proto, sep, rest = ep.partition("/")
    host, colon, port = rest.rpartition(":")
    if not sep or proto not in ("tcp", "udp", "tls", "quic") or not colon or not host or not port.isdigit() \
            or not 0 <= int(port) <= 65535:
        raise BusError(f"endpoint {ep!r} is not PROTO/HOST:PORT (e.g. tcp/192.168.1.10:{DEFAULT_PORT})")
    return ep


@dataclass(frozen=True)
class Reply:
    key: str
    payload: bytes
    ok: bool        # False: the server answered with an error (payload says which)


class Handle:
    """Something declared on the bus; close() undeclares it (idempotent)."""

    def __init__(self, obj: Any) -> None:
        self._obj = obj

    def close(self) -> None:
        obj, self._obj = self._obj, None
        if obj is not None:
            try:
                obj.undeclare()
            except zenoh.ZError:  # the session closed first: nothing left to undeclare
                pass


H = TypeVar("H", bound=Handle)


class Publisher(Handle):
    def __init__(self, obj: Any) -> None:
        super().__init__(obj)
        self._put = obj.put

    def put(self, payload: bytes) -> None:
        try:
            self._put(payload)
        except zenoh.ZError as e:
            raise BusError(f"publish failed: {e}") from None


@dataclass
class BusStats:
    callback_errors: int = 0


class Bus:
    """One Zenoh session. Callbacks run on Zenoh's threads: keep them short, never block."""

    def __init__(self, config: BusConfig, on_wait: Callable[[str], None] | None = None) -> None:
        """on_wait(message): called once if a client has to wait for its router."""
        self.config = config
        self.stats = BusStats()
        self._lock = threading.Lock()
        self._handles: list[Handle] = []
        self._session = self._open(config, on_wait)

    @staticmethod
    def _open(config: BusConfig, on_wait: Callable[[str], None] | None) -> Any:
        where = ", ".join(config.listen or config.connect) or "scouting"
        deadline = None if config.open_wait_s is None else time.monotonic() + config.open_wait_s
        t0, told = time.monotonic(), 0
        while True:
            try:
                return zenoh.open(config.zenoh_config())
            except zenoh.ZError as e:
                reason = str(e).split(" at ")[0]
                if config.mode != "client" or (deadline is not None and time.monotonic() >= deadline):
                    raise BusError(f"cannot open the bus ({config.mode} on {where}): {reason} "
                                   "(is the teacher running there, and is the key right?)") from None
            if on_wait is not None and told < 2 and time.monotonic() - t0 >= (0.0, NOT_YET_S)[told]:
                on_wait(f"waiting for the teacher at {where}" if told == 0 else
                        f"still no teacher at {where}: is it running there, and is this the station's key?")
                told += 1
            time.sleep(OPEN_RETRY_S)

    @property
    def closed(self) -> bool:
        return bool(self._session.is_closed())

    def _keep(self, h: H) -> H:
        with self._lock:
            self._handles.append(h)
        return h

    def _guard(self, fn: Callable[..., None]) -> Callable[..., None]:
        """An exception in a callback is a bug in the classroom, not in Zenoh: log it, count it,
        keep the session's thread alive."""
        def call(*args: Any) -> None:
            try:
                fn(*args)
            except Exception:  # noqa: BLE001 - see the docstring
                self.stats.callback_errors += 1
                log.exception("bus callback failed")
        return call

    # --- data
    def publisher(self, key: str, *, history: bool = False, express: bool = True) -> Publisher:
        """A publisher on `key`. history=True keeps the last sample for late joiners
        (`subscribe(..., history=True)` gets it at once, also after this side restarts)."""
        keys.check_key(key)
        obj: Any
        try:
            if history:
                obj = zext.declare_advanced_publisher(self._session, key, cache=zext.CacheConfig(1),
                                                      publisher_detection=True,
                                                      congestion_control=zenoh.CongestionControl.BLOCK)
            else:
                obj = self._session.declare_publisher(key, express=express, priority=zenoh.Priority.REAL_TIME,
                                                      congestion_control=zenoh.CongestionControl.DROP)
        except zenoh.ZError as e:
            raise BusError(f"cannot publish on {key}: {e}") from None
        return self._keep(Publisher(obj))

    def subscribe(self, key_expr: str, callback: Callable[[str, bytes], None], *, history: bool = False) -> Handle:
        """callback(key, payload) for every sample on key_expr (deletions are skipped)."""
        put = zenoh.SampleKind.PUT
        guarded = self._guard(callback)

        def on_sample(s: Any) -> None:
            if s.kind == put:
                guarded(str(s.key_expr), s.payload.to_bytes())
        obj: Any
        try:
            if history:
                obj = zext.declare_advanced_subscriber(
                    self._session, key_expr, on_sample,
                    history=zext.HistoryConfig(detect_late_publishers=True, max_samples=1))
            else:
                obj = self._session.declare_subscriber(key_expr, on_sample)
        except zenoh.ZError as e:
            raise BusError(f"cannot subscribe to {key_expr}: {e}") from None
        return self._keep(Handle(obj))

    # --- services
    def serve(self, key_expr: str, handler: Callable[[str, bytes | None], bytes]) -> Handle:
        """Answer queries on key_expr with handler(key, payload) -> reply bytes. A handler that
        raises ServiceError answers with an error reply carrying its message."""
        def on_query(q: Any) -> None:
            key = str(q.key_expr)
            payload = q.payload.to_bytes() if q.payload is not None else None
            try:
                q.reply(q.key_expr, handler(key, payload))
            except ServiceError as e:
                q.reply_err(str(e).encode())
            except Exception:  # noqa: BLE001 - a bug: answer, log, keep serving
                self.stats.callback_errors += 1
                log.exception("service %s failed", key)
                q.reply_err(b"internal error")
            finally:
                q.drop()
        try:
            obj = self._session.declare_queryable(key_expr, on_query)
        except zenoh.ZError as e:
            raise BusError(f"cannot serve {key_expr}: {e}") from None
        return self._keep(Handle(obj))

    def query(self, key: str, payload: bytes | None = None, timeout_s: float = 1.0) -> list[Reply]:
        """Every reply to one query (blocks until the replies are in or timeout_s has passed)."""
        out = []
        try:
            for r in self._session.get(key, payload=payload, timeout=timeout_s):
                ok, err = r.ok, r.err
                if ok is not None:
                    out.append(Reply(str(ok.key_expr), ok.payload.to_bytes(), True))
                elif err is not None:
                    out.append(Reply(key, err.payload.to_bytes(), False))
        except zenoh.ZError as e:
            raise BusError(f"query {key} failed: {e}") from None
        return out

    # --- presence
    def announce(self, key: str) -> Handle:
        """Be present under key until the handle (or the session) closes or the link dies."""
        keys.check_key(key)
        try:
            return self._keep(Handle(self._session.liveliness().declare_token(key)))
        except zenoh.ZError as e:
            raise BusError(f"cannot announce {key}: {e}") from None

    def watch_presence(self, key_expr: str, callback: Callable[[str, bool], None]) -> Handle:
        """callback(key, alive) for everything present now and every arrival and departure."""
        put = zenoh.SampleKind.PUT
        guarded = self._guard(callback)

        def on_sample(s: Any) -> None:
            guarded(str(s.key_expr), s.kind == put)
        try:
            obj = self._session.liveliness().declare_subscriber(key_expr, on_sample, history=True)
        except zenoh.ZError as e:
            raise BusError(f"cannot watch {key_expr}: {e}") from None
        return self._keep(Handle(obj))

    def routers(self) -> int:
        """How many routers this session is connected to now (a student: 1 when the teacher is up)."""
        try:
            return len(self._session.info.routers_zid())
        except zenoh.ZError:
            return 0

    def close(self) -> None:
        with self._lock:
            handles, self._handles = self._handles, []
        for h in handles:
            h.close()
        try:
            self._session.close()
        except zenoh.ZError:
            pass

    def __enter__(self) -> Bus:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class ServiceError(Exception):
    """A service refuses a request; the message goes back to the caller as the error reply."""


# --- access control ---------------------------------------------------------------------------

_EVERY_MESSAGE = ["put", "delete", "declare_subscriber", "query", "reply", "declare_queryable",
                  "liveliness_token", "liveliness_query", "declare_liveliness_subscriber"]


@dataclass(frozen=True)
class StationAcl:
    """Everyone authenticated may read everything under the classroom's root and ask the teacher's
    services; station S may publish, be present and serve only under its own prefix."""
    stations: Sequence[str]
    readers: Sequence[str] = field(default_factory=tuple)  # read-only users (ROS bridges, observers)

    def config(self) -> dict[str, Any]:
        root = keys.ROOT
        everything = [f"{root}/**", f"{root}/**/@adv/**"]
        rules: list[dict[str, Any]] = [
            {"id": "egress", "permission": "allow", "flows": ["egress"], "messages": _EVERY_MESSAGE,
             "key_exprs": everything},
            {"id": "read", "permission": "allow", "flows": ["ingress"],
             "messages": ["declare_subscriber", "declare_liveliness_subscriber", "liveliness_query"],
             "key_exprs": everything},
            # queries only towards the teacher: a station's own services (e.g. its source
            # selection) can be asked by the teacher alone
            {"id": "ask", "permission": "allow", "flows": ["ingress"], "messages": ["query"],
             "key_exprs": [f"{keys.SERVICES}/**", f"{keys.TEACHER}/**", f"{keys.TEACHER}/**/@adv/**"]},
        ]
        subjects: list[dict[str, Any]] = [{"id": "anyone"}]
        policies: list[dict[str, Any]] = [{"rules": ["egress", "read", "ask"], "subjects": ["anyone"]}]
        for name in self.stations:
            keys.check_name(name)
            rules.append({"id": f"own/{name}", "permission": "allow", "flows": ["ingress"],
                          "messages": ["put", "delete", "liveliness_token", "declare_queryable", "reply"],
                          "key_exprs": [f"{keys.station(name)}/**"]})
            subjects.append({"id": f"station/{name}", "usernames": [name]})
            policies.append({"rules": [f"own/{name}"], "subjects": [f"station/{name}"]})
        return {"enabled": True, "default_permission": "deny", "rules": rules, "subjects": subjects,
                "policies": policies}

