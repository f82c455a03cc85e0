"""Several hosts in one simulated room, each as if it ran on its own computer: a coroutine
(greenlet) per host, one running at a time, in simulated time.

A host's code is the production pipeline: it blocks in its transport (waiting for a reply) and
in its clock (waiting for the next poll), both of which end in `Arena.run_until`. Called from a
host, that hands control back here; the scheduler runs the arena until the earliest host may go
on (its time has come, or its wait condition holds after an event) and resumes that host alone.
So ten hosts' round trips overlap in simulated time as ten computers' would, instead of queueing
behind each other, and a run stays deterministic: the order is fixed by simulated time and by
the hosts' order on ties. Greenlets, not threads: a switch costs a microsecond and never waits
for the operating system to schedule a thread (hundreds of microseconds on a busy machine).
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import greenlet

from .events import EventLoop

Stop = Callable[[], bool] | None


@dataclass
class _Host:
    coroutine: greenlet.greenlet
    until: float = 0.0
    stop: Stop = None
    started: bool = False
    done: bool = False


class HostCoroutines:
    def __init__(self, loop: EventLoop) -> None:
        self.loop = loop
        self._hosts: dict[greenlet.greenlet, _Host] = {}
        self._scheduler: greenlet.greenlet | None = None

    def in_host(self) -> bool:
        """Whether the caller is one of the hosts (its waits go through wait())."""
        return greenlet.getcurrent() in self._hosts

    def wait(self, until: float, stop: Stop) -> bool:
        """A host's `run_until`: give way until `until`, or until `stop` holds after an event
        (True then, as EventLoop.run_until)."""
        host = self._hosts[greenlet.getcurrent()]
        host.until, host.stop = until, stop
        assert self._scheduler is not None
        return bool(self._scheduler.switch())

    def run(self, bodies: list[Callable[[], None]]) -> None:
        """Run every host's body to its end (each starts as if waiting until now). An exception
        in one ends the run: the others are stopped (GreenletExit at their wait) and it is
        raised here."""
        self._scheduler = greenlet.getcurrent()
        hosts = [_Host(greenlet.greenlet(body), until=self.loop.now) for body in bodies]
        self._hosts = {h.coroutine: h for h in hosts}
        try:
            while True:
                live = [h for h in hosts if not h.done]
                if not live:
                    break
                host, result = self._next(live)
                if host.started:
                    host.coroutine.switch(result)
                else:  # its body starts
                    host.started = True
                    host.coroutine.switch()
                host.done = host.coroutine.dead
        finally:
            for h in hosts:
                if not h.coroutine.dead:
                    h.coroutine.throw(greenlet.GreenletExit)
            self._hosts = {}

    def _next(self, live: list[_Host]) -> tuple[_Host, bool]:
        """Run the arena until one host may go on: that host (the first one on a tie) and
        whether its condition fired."""
        until = min(h.until for h in live)
        stops = [h.stop for h in live if h.stop is not None]
        fired = self.loop.run_until(until, (lambda: any(s() for s in stops)) if stops else None)
        if fired:
            for h in live:
                if h.stop is not None and h.stop():
                    return h, True
        return next(h for h in live if h.until <= self.loop.now), False
