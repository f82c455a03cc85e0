"""uvicorn in a thread of the teacher's process, bound to 127.0.0.1 unless told otherwise."""
from __future__ import annotations

import threading
import time
from typing import Any

import uvicorn

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8080


class DashboardError(Exception):
    """The dashboard cannot be served (one line)."""


class DashboardServer:
    def __init__(self, app: Any, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT) -> None:
        self.host = host
        config = uvicorn.Config(app, host=host, port=port, log_level="warning", access_log=False,
                                lifespan="off", ws="auto", ws_ping_interval=None)
        self._server = uvicorn.Server(config)
        self._thread = threading.Thread(target=self._server.run, name="dashboard", daemon=True)
        self.port = port

    def start(self, timeout_s: float = 10.0) -> DashboardServer:
        self._thread.start()
        t_end = time.monotonic() + timeout_s
        while not self._server.started:
            if not self._thread.is_alive():
                raise DashboardError(f"cannot serve the dashboard on {self.host}:{self.port} "
                                     "(is the port in use? --http HOST:PORT)")
            if time.monotonic() > t_end:
                raise DashboardError(f"the dashboard did not start on {self.host}:{self.port}")
            time.sleep(0.01)
        sockets = [s for srv in getattr(self._server, "servers", []) for s in srv.sockets]
        if sockets:
            self.port = int(sockets[0].getsockname()[1])  # port 0: the one the system chose
        return self

    @property
    def url(self) -> str:
        host = "127.0.0.1" if self.host in ("0.0.0.0", "") else self.host
        return f"http://{host}:{self.port}"

    def stop(self) -> None:
        self._server.should_exit = True
        self._thread.join(timeout=5.0)


def parse_http(text: str) -> tuple[str, int]:
    """HOST:PORT (HOST defaults to 127.0.0.1; PORT 0 lets the system choose)."""
    host, sep, port = text.rpartition(":")
    if not sep or not port.isdigit() or not 0 <= int(port) <= 65535:
        raise DashboardError(f"--http {text!r}: expected HOST:PORT, e.g. 127.0.0.1:{DEFAULT_PORT}")
    return host.strip("[]") or DEFAULT_HOST, int(port)
