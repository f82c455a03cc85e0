"""The simulated Crazyflie's CRTP side: a UDP server that cflib's udp driver connects to.

`uwbloc sim --serve-udp PORT` runs one of these so the host daemon (or cfclient) reaches the
simulator through real cflib over `udp://127.0.0.1:PORT`. The wire format is cflib's udp driver's:
one CRTP packet per datagram, [header][0..30 data bytes], header = port << 4 | channel.

What cflib asks while connecting, and the answers it gets here (the firmware's):
  link port 15    ch 1 "source" -> 30 bytes starting "Bitcraze Crazyflie" (cflib: it is a Crazyflie)
                  ch 0 echo, null packets (header 0xF3/0xFF, cflib's udp scan) -> a null packet
  platform 13     ch 1 protocol version -> [0][version]; firmware version; device type name
                  ch 2 the app channel -> the plug-in handler; ch 0 commands are echoed
  log 5           reset, TOC info/items (V2), blocks create/append/start/stop/delete, data every period
  memory 4        number of memories -> 0
  param 2         TOC info/items, read, write, misc
  localization 6  ch 0 external position (cflib extpos: x, y, z as three float32) -> on_external_position
Everything else (setpoints, the other localization packets, console) is received and ignored, as
a grounded Crazyflie without those modules would.

The handler, log getters and param setters all run on the server thread, one call at a time,
in wall-clock time: handler(request, now_s) with now_s = clock() when the request arrived.
"""
from __future__ import annotations

import errno
import ipaddress
import logging
import socket
import struct
import threading
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from types import TracebackType

from uwbloc.link.transport import LinkError
from uwbloc.link.uri import DEFAULT_UDP_PORT

from .crtp_log import CH_CONTROL, CH_DATA, CH_TOC, LogBlocks, LogToc
from .crtp_param import ParamSession, Params
from .crtp_toc import Getter, LogVar, ParamVar, log_vars_from

log = logging.getLogger("uwbloc.sim.crtp")

PORT_PARAM, PORT_MEM, PORT_LOG, PORT_LOCALIZATION, PORT_PLATFORM, PORT_LINK = 2, 4, 5, 6, 13, 15
LOC_POSITION = 0
_EXTPOS = struct.Struct("<fff")
PLATFORM_COMMAND, PLATFORM_VERSION, PLATFORM_APP = 0, 1, 2
VERSION_PROTOCOL, VERSION_FIRMWARE, VERSION_DEVICE_TYPE = 0, 1, 2
LINK_ECHO, LINK_SOURCE, LINK_SINK = 0, 1, 2
MEM_CH_INFO, MEM_CMD_VERSION, MEM_CMD_COUNT, MEM_CMD_DETAILS = 0, 0, 1, 2
NULL_PACKET = b"\xff"
MAX_DATA = 30
DEFAULT_PORT = DEFAULT_UDP_PORT  # the first port cflib's udp driver scans

#: The app-channel plug-in: request bytes and the time it arrived -> reply bytes, or None for none.
AppHandler = Callable[[bytes, float], "bytes | None"]


class ServeError(LinkError, ValueError):
    """The server cannot serve as asked (bad host or port, port in use); one line says why.
    Bad input to the user (ValueError); a LinkError so the CLI's link-error handling covers it."""


@dataclass(frozen=True)
class Identity:
    """What the simulated Crazyflie says it is."""

    # 10: 16-bit TOC ids (>= 4) and the parameter misc commands of firmware 2022-2024, without
    # the supervisor port (>= 12) that cflib would then use for arming.
    protocol_version: int = 10
    firmware_version: str = "uwbloc-sim"
    device_type: str = "uwbloc simulated Crazyflie"


@dataclass
class ServerStats:
    packets_in: int = 0
    packets_out: int = 0
    app_requests: int = 0
    app_replies: int = 0
    handler_errors: int = 0
    tick_errors: int = 0
    log_packets: int = 0
    ignored: int = 0
    clients: int = 0


@dataclass
class _Client:
    blocks: LogBlocks
    param: ParamSession = field(default_factory=ParamSession)
    last_seen: float = 0.0


def check_serve_address(host: str, port: int) -> tuple[str, int]:
    """Loopback only: the simulator has no business on a network."""
    if not isinstance(port, int) or isinstance(port, bool) or not 0 <= port <= 65535:
        raise ServeError(f"UDP port {port!r} is not a number 0..65535 (0 picks a free one)")
    name = "127.0.0.1" if host == "localhost" else host
    try:
        ip = ipaddress.ip_address(name)
    except ValueError:
        raise ServeError(f"serve address {host!r} is not an IP address; the simulator serves on 127.0.0.1") from None
    if ip.version != 4 or not ip.is_loopback:
        raise ServeError(f"refusing to serve on {host}: the simulated Crazyflie listens on loopback only "
                         "(127.0.0.1), cflib's udp driver speaks IPv4")
    return name, port


class CrtpUdpServer:
    """Serve one simulated Crazyflie over UDP; start()/stop() run it on a thread of its own."""

    def __init__(self, app_handler: AppHandler,
                 log_vars: Mapping[str, Getter] | Iterable[LogVar] = (),
                 params: Iterable[ParamVar] = (), *, port: int = DEFAULT_PORT, host: str = "127.0.0.1",
                 clock: Callable[[], float] = time.monotonic, identity: Identity = Identity(),
                 client_timeout_s: float = 10.0, tick: Callable[[float], None] | None = None,
                 on_external_position: Callable[[tuple[float, float, float]], None] | None = None) -> None:
        """client_timeout_s: a client silent this long is forgotten (its log blocks stop) once
        another client shows up; cflib gives no goodbye over UDP. tick(now_s), if given, runs on
        the server thread before each packet is handled and each log sample taken, and at least
        every 50 ms: the place to advance a real-time simulation."""
        self._host, self._port = check_serve_address(host, port)
        self._handler = app_handler
        self._log = LogToc(log_vars_from(log_vars))
        self._params = Params(list(params))
        self._clock = clock
        self._identity = identity
        self._client_timeout_s = client_timeout_s
        self._tick = tick
        self._on_external_position = on_external_position
        self._clients: dict[tuple[str, int], _Client] = {}
        self._sock: socket.socket | None = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._t0 = 0.0
        self.stats = ServerStats()

    # --- life cycle

    @property
    def port(self) -> int:
        """The bound port (the one the OS picked when constructed with port=0)."""
        return self._port

    @property
    def uri(self) -> str:
        return f"udp://{self._host}:{self._port}"

    def bind(self) -> None:
        if self._sock is not None:
            return
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        # No SO_REUSEADDR: for UDP it would let two simulators share a port and split its packets.
        try:
            sock.bind((self._host, self._port))
        except OSError as e:
            sock.close()
            if e.errno == errno.EADDRINUSE:
                raise ServeError(f"UDP port {self._port} on {self._host} is already in use "
                                 "(another simulator running? pick another with --serve-udp PORT)") from None
            raise ServeError(f"cannot bind UDP {self._host}:{self._port}: {e.strerror or e}") from None
        self._port = sock.getsockname()[1]
        self._sock = sock
        self._t0 = self._clock()
        self._stop.clear()

    def start(self) -> CrtpUdpServer:
        self.bind()
        if self._thread is None:
            self._thread = threading.Thread(target=self._loop, name=f"crtp-udp-{self._port}", daemon=True)
            self._thread.start()
        return self

    def serve_forever(self) -> None:
        """Serve on the calling thread until stop() (from another thread) or KeyboardInterrupt."""
        self.bind()
        try:
            self._loop()
        finally:
            self._close_socket()

    def stop(self) -> None:
        self._stop.set()
        t, self._thread = self._thread, None
        if t is not None and t is not threading.current_thread():
            t.join(timeout=2.0)
        self._close_socket()

    def _close_socket(self) -> None:
        s, self._sock = self._sock, None
        if s is not None:
            s.close()
        self._clients.clear()

    def __enter__(self) -> CrtpUdpServer:
        return self.start()

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.stop()

    # --- the loop

    def _loop(self) -> None:
        sock = self._sock
        assert sock is not None
        while not self._stop.is_set():
            uptime = self._clock() - self._t0
            wait = 0.05  # bounds how long stop() waits
            for c in self._clients.values():
                due = c.blocks.next_due()
                if due is not None:
                    wait = min(wait, max(0.0, due - uptime))
            sock.settimeout(wait if wait > 0 else 0.0001)
            try:
                data, addr = sock.recvfrom(64)
            except (TimeoutError, BlockingIOError):
                data, addr = b"", None
            except OSError as e:
                if self._stop.is_set() or self._sock is None:
                    break
                log.debug("recvfrom: %s", e)  # e.g. an ICMP error reported for a vanished client
                continue
            if self._tick is not None:
                try:
                    self._tick(self._clock())
                except Exception:
                    self.stats.tick_errors += 1  # logged once: it would recur every 50 ms
                    (log.exception if self.stats.tick_errors == 1 else log.debug)("tick failed")
            if addr is not None and data:
                self.stats.packets_in += 1
                self._dispatch(sock, data, addr)
            self._send_due_logs(sock)

    def _send(self, sock: socket.socket, addr: tuple[str, int], port: int, channel: int, data: bytes) -> None:
        if len(data) > MAX_DATA:
            log.error("dropping a %d-byte reply on port %d channel %d (CRTP carries 30)", len(data), port, channel)
            return
        try:
            sock.sendto(bytes([(port & 0x0F) << 4 | (channel & 0x03)]) + data, addr)
            self.stats.packets_out += 1
        except OSError as e:
            log.debug("sendto %s: %s", addr, e)

    def _client(self, addr: tuple[str, int], now: float) -> _Client:
        c = self._clients.get(addr)
        if c is None:
            # A new client: forget the ones that went quiet (a restarted daemon has a new port).
            for a in [a for a, old in self._clients.items() if now - old.last_seen > self._client_timeout_s]:
                del self._clients[a]
            c = self._clients[addr] = _Client(LogBlocks(self._log))
            self.stats.clients += 1
            log.info("client %s:%d", *addr)
        c.last_seen = now
        return c

    def _dispatch(self, sock: socket.socket, data: bytes, addr: tuple[str, int]) -> None:
        header, payload = data[0], data[1:]
        if header & 0xF3 == 0xF3:  # null packet: what cflib's udp scan probes with
            try:
                sock.sendto(NULL_PACKET, addr)
                self.stats.packets_out += 1
            except OSError:
                pass
            return
        port, channel = header >> 4, header & 0x03
        now = self._clock()
        uptime = now - self._t0
        client = self._client(addr, uptime)
        reply: bytes | None = None
        if port == PORT_PLATFORM and channel == PLATFORM_APP:
            self._app(sock, addr, payload, now)
            return
        if port == PORT_LINK:
            if channel == LINK_ECHO:
                reply = payload
            elif channel == LINK_SOURCE:
                reply = b"Bitcraze Crazyflie".ljust(MAX_DATA, b"\0")
        elif port == PORT_PLATFORM:
            reply = self._platform(channel, payload)
        elif port == PORT_LOG:
            if channel == CH_TOC:
                reply = self._log.handle_toc(payload)
            elif channel == CH_CONTROL:
                reply, now_packets = client.blocks.control(payload, uptime)
                self._send(sock, addr, port, channel, reply)
                for p in now_packets:
                    self._send(sock, addr, PORT_LOG, CH_DATA, p)
                return
        elif port == PORT_PARAM:
            reply = self._params.handle(client.param, channel, payload)
        elif port == PORT_MEM:
            reply = self._memory(channel, payload)
        elif (port == PORT_LOCALIZATION and channel == LOC_POSITION and len(payload) == _EXTPOS.size
              and self._on_external_position is not None):
            self._on_external_position(_EXTPOS.unpack(bytes(payload)))
            return
        if reply is None:
            self.stats.ignored += 1
            return
        self._send(sock, addr, port, channel, reply)

    def _app(self, sock: socket.socket, addr: tuple[str, int], request: bytes, now: float) -> None:
        self.stats.app_requests += 1
        try:
            reply = self._handler(bytes(request), now)
        except Exception:
            self.stats.handler_errors += 1
            log.exception("app-channel handler failed on %s", request.hex())
            return
        if reply is not None:
            self.stats.app_replies += 1
            self._send(sock, addr, PORT_PLATFORM, PLATFORM_APP, bytes(reply))

    def _platform(self, channel: int, payload: bytes) -> bytes | None:
        if channel == PLATFORM_COMMAND:
            return payload  # the firmware acts on the command (none apply here) and echoes it
        if channel != PLATFORM_VERSION or not payload:
            return None
        cmd = payload[0]
        if cmd == VERSION_PROTOCOL:
            return struct.pack("<Bi", cmd, self._identity.protocol_version)
        if cmd == VERSION_FIRMWARE:
            return bytes([cmd]) + self._identity.firmware_version.encode()[: MAX_DATA - 1]
        if cmd == VERSION_DEVICE_TYPE:
            return bytes([cmd]) + self._identity.device_type.encode()[: MAX_DATA - 1]
        return None

    def _memory(self, channel: int, payload: bytes) -> bytes | None:
        if channel != MEM_CH_INFO or not payload:
            return None  # reads and writes: there is no memory to address
        if payload[0] == MEM_CMD_COUNT:
            return bytes([MEM_CMD_COUNT, 0])
        if payload[0] == MEM_CMD_DETAILS:
            return bytes(payload[:2])  # too short to describe a memory: cflib's "no such memory"
        return None

    def _send_due_logs(self, sock: socket.socket) -> None:
        if not self._clients:
            return
        uptime = self._clock() - self._t0
        for addr, c in list(self._clients.items()):
            for p in c.blocks.due(uptime):
                self.stats.log_packets += 1
                self._send(sock, addr, PORT_LOG, CH_DATA, p)
