"""Hosts side by side in simulated time (sim/hosts.py): each waits as if alone, the scheduler
interleaves them by simulated time, conditions fire after the event that makes them true, and a
failing host ends the run with its error while the others are stopped."""
from __future__ import annotations

import pytest

from uwbloc.sim.events import EventLoop
from uwbloc.sim.hosts import HostCoroutines


def test_hosts_interleave_by_simulated_time_and_conditions_fire_on_events() -> None:
    loop = EventLoop()
    hosts = HostCoroutines(loop)
    log: list[tuple[str, float, bool]] = []
    box: list[int] = []
    loop.at(0.0035, lambda _: box.append(1))  # the "reply" host b waits for

    def waits(name: str, until: float, stop: object = None) -> None:
        fired = hosts.wait(until, stop)  # type: ignore[arg-type]
        log.append((name, loop.now, fired))

    def a() -> None:
        for _ in range(3):
            waits("a", loop.now + 0.002)

    def b() -> None:
        waits("b", 0.010, lambda: bool(box))  # fires at 3.5 ms, the event's time
        waits("b", 0.005)

    assert not hosts.in_host()
    hosts.run([a, b])
    assert [(n, round(t, 4), r) for n, t, r in log] == [
        ("a", 0.002, False), ("b", 0.0035, True), ("a", 0.004, False), ("b", 0.005, False), ("a", 0.006, False)]


def test_a_failing_host_ends_the_run_and_the_others_are_stopped() -> None:
    loop = EventLoop()
    hosts = HostCoroutines(loop)
    stopped: list[str] = []

    def waits_forever() -> None:
        try:
            while True:
                hosts.wait(loop.now + 0.001, None)
        finally:
            stopped.append("waiter")

    def fails() -> None:
        hosts.wait(0.0105, None)
        raise ValueError("bad reply")

    with pytest.raises(ValueError, match="bad reply"):
        hosts.run([waits_forever, fails])
    assert stopped == ["waiter"] and 0.0105 <= loop.now < 0.012
