"""Several hosts in one simulated room, each as if it ran on its own computer: a thread per
host, and only one of them running at a time, in simulated time.

A host's code is the production pipeline: it blocks in its transport (waiting for a reply) and
in its clock (waiting for the next poll), both of which end in `Arena.run_until`. Called from a
host's thread, that hands control back here; the scheduler runs the arena until the earliest
host may go on (its time has come, or its wait condition holds after an event) and resumes that
host alone. So ten hosts' round trips overlap in simulated time as ten computers' would, instead
of queueing behind each other, and a run stays deterministic: the order is fixed by simulated
time and by the hosts' order on ties.
"""
from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass

from .events import EventLoop

Stop = Callable[[], bool] | None


class _Aborted(Exception):
    """Raised in a host's thread when the run ends early (another host failed)."""


@dataclass
class _Host:
    body: Callable[[], None]
    go: threading.Semaphore
    until: float = 0.0
    stop: Stop = None
    result: bool = False
    done: bool = False
    error: BaseException | None = None


class HostThreads:
    def __init__(self, loop: EventLoop) -> None:
        self.loop = loop
        self._hosts: list[_Host] = []
        self._local = threading.local()
        self._back = threading.Semaphore(0)
        self._aborted = False

    def in_host(self) -> bool:
        """Whether the calling thread is one of the hosts (its waits go through wait())."""
        return getattr(self._local, "host", None) is not None

    def wait(self, until: float, stop: Stop) -> bool:
        """A host's `run_until`: give way until `until`, or until `stop` holds after an event
        (True then, as EventLoop.run_until)."""
        host: _Host = self._local.host
        host.until, host.stop = until, stop
        self._back.release()
        host.go.acquire()
        if self._aborted:
            raise _Aborted
        return host.result

    def _main(self, host: _Host) -> None:
        self._local.host = host
        host.go.acquire()
        try:
            if not self._aborted:
                host.body()
        except _Aborted:
            pass
        except BaseException as e:  # handed to run(), which raises it in the caller's thread
            host.error = e
        host.done = True
        self._back.release()

    def run(self, bodies: list[Callable[[], None]]) -> None:
        """Run every host's body to its end (each starts as if waiting until now)."""
        hosts = [_Host(b, threading.Semaphore(0), until=self.loop.now) for b in bodies]
        self._hosts = hosts
        threads = [threading.Thread(target=self._main, args=(h,), daemon=True) for h in hosts]
        for t in threads:
            t.start()
        try:
            while True:
                live = [h for h in hosts if not h.done]
                if not live:
                    break
                host = self._next(live)
                host.go.release()
                self._back.acquire()
                if host.error is not None:
                    raise host.error
        finally:
            self._aborted = True
            for h in hosts:
                if not h.done:
                    h.go.release()
            for t in threads:
                t.join(timeout=5.0)

    def _next(self, live: list[_Host]) -> _Host:
        """Run the arena until one host may go on; that host (the first one on a tie)."""
        until = min(h.until for h in live)
        stops = [h.stop for h in live if h.stop is not None]
        fired = self.loop.run_until(until, (lambda: any(s() for s in stops)) if stops else None)
        for h in live:
            if fired and h.stop is not None and h.stop():
                h.result = True
                return h
        host = next(h for h in live if h.until <= self.loop.now)
        host.result = False
        return host
