"""Fixtures for the classroom's tests: buses on loopback endpoints with free ports, multicast
scouting off, everything closed at the end; every wait is bounded."""
from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from uwbloc.classroom.bus import Bus, BusConfig, StationAcl
from uwbloc.classroom.credentials import load_or_create
from uwbloc.classroom_sim.session import free_port

STATIONS = ("cf1", "cf2")


def wait_until(predicate: Callable[[], bool], timeout_s: float = 5.0, poll_s: float = 0.01) -> float | None:
    """Seconds until predicate() holds, None after timeout_s."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        if predicate():
            return time.monotonic() - t0
        time.sleep(poll_s)
    return None


class Buses:
    """A router with the stations' access control, and clients that connect to it."""

    def __init__(self, directory: Path) -> None:
        self.secrets = load_or_create(directory, list(STATIONS), ("observer",))
        self.endpoint = f"tcp/127.0.0.1:{free_port()}"
        self.opened: list[Bus] = []

    def router(self) -> Bus:
        return self._keep(Bus(BusConfig(mode="router", listen=(self.endpoint,),
                                        dictionary_file=str(self.secrets.dictionary_file),
                                        access_control=StationAcl(STATIONS, ("observer",)).config())))

    def client(self, user: str | None, password: str | None = None, wait_s: float | None = 5.0) -> Bus:
        if user is not None and password is None:
            password = self.secrets.station_keys[user]
        return self._keep(Bus(BusConfig(mode="client", connect=(self.endpoint,), user=user, password=password,
                                        open_wait_s=wait_s)))

    def _keep(self, bus: Bus) -> Bus:
        self.opened.append(bus)
        return bus

    def close(self) -> None:
        for b in reversed(self.opened):
            b.close()


@pytest.fixture
def buses(tmp_path: Path) -> Iterator[Buses]:
    b = Buses(tmp_path / "teacher")
    try:
        yield b
    finally:
        b.close()


ROOM_FILE = "1: {x: 0.0, y: 0.0, z: 0.2}\n2: {x: 0.0, y: 6.0, z: 0.2}\n3: {x: 6.0, y: 0.0, z: 0.2}\n" \
            "4: {x: 6.0, y: 6.0, z: 0.2}\n5: {x: 2.0, y: 3.0, z: 2.9}\n6: {x: 4.0, y: 3.0, z: 2.9}\n"


def make_teacher(directory: Path, names: tuple[str, ...] = STATIONS, mocap: object = None,  # type: ignore[no-untyped-def]
                 slot_count: int | None = None):
    """A teacher on a free loopback port, its registry of simulated Crazyflies (in `slot_count`
    TWR time slots, by radio address, when given), the simulated room's base station behind the
    Run button."""
    from uwbloc.classroom.calibration import SelfLocalization
    from uwbloc.classroom.registry import Crazyflie, Registry
    from uwbloc.classroom.teacher import Teacher, TeacherConfig
    from uwbloc.scenario import load_scenario
    from uwbloc.sim.serial_link import SimSerialPort

    room = load_scenario(None)
    reg = directory / "registry.yaml"
    Registry([Crazyflie(f"E7E7E7E7{i + 1:02X}", n, "sim://", f"student {i + 1}") for i, n in enumerate(names)],
             reg, slot_count).save()
    cal = SelfLocalization(lambda: SimSerialPort(room.arena), room.anchors.ids)
    return Teacher(TeacherConfig(directory / "teacher", listen=(f"tcp/127.0.0.1:{free_port()}",), registry_file=reg),
                   mocap=mocap, self_localization=cal)


@pytest.fixture
def teacher(tmp_path: Path):  # type: ignore[no-untyped-def]
    t = make_teacher(tmp_path).start()
    try:
        yield t
    finally:
        t.stop()
