"""The registry (seed 4.5): every Crazyflie of the course, keyed by its radio address, with a
unique name, the student it is assigned to, and its flying area; persistent in a YAML file.

    # uwbloc classroom registry
    slots: 4                                 # optional: the room's TWR time slots (0-MAX_SLOTS)
    crazyflies:
      E7E7E7E701:                            # radio address, 10 hex digits
        name: cf1                            # unique; the motion-capture rigid body has this name
        uri: radio://0/80/2M/E7E7E7E701      # optional (default: radio://0/80/2M/<address>)
        student: Alice                       # optional
        area: {min: [0, 0, 0], max: [3, 3, 2]}   # optional flying area (m)
        slot: 2                              # optional TWR time slot (needs slots)

With `slots`, every station ranges in its Crazyflie's slot: the entry's `slot`, or else the
radio address's last byte modulo `slots` (what the deck takes by itself). Two Crazyflies in one
slot would collide on the air, so a registry that puts two there is refused, naming both.

The radio address is the primary identifier, as in the seed's course without Vicon; the name is
what everything else (bus keys, station keys, rigid bodies) goes by.
"""
from __future__ import annotations

import re
import threading
from collections.abc import Iterable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import yaml

from uwbloc.inputs import InputFileError, load_yaml_file
from uwbloc.link.uri import UriError, parse_radio_uri, parse_udp_uri
from uwbloc.configfile import ConfigError
from uwbloc.protocol import MAX_SLOTS

from . import keys
from .areas import Area, AreaError
from .credentials import write_private
from .pipeline_link import check_slot_assignment

_ADDRESS = re.compile(r"[0-9A-F]{10}")
_ENTRY_KEYS = ("name", "uri", "student", "area", "slot")
_FILE_KEYS = ("crazyflies", "slots")


class RegistryError(ValueError):
    """The registry file or a change to it is unusable (one line naming the entry)."""


@dataclass(frozen=True)
class Crazyflie:
    address: str        # 10 upper-case hex digits
    name: str
    uri: str
    student: str = ""
    area: Area | None = None
    slot: int | None = None   # its TWR time slot; None: the radio address's (see slot_of)


def default_uri(address: str) -> str:
    return f"radio://0/80/2M/{address}"


def check_uri(uri: str, address: str, where: str) -> str:
    """radio:// (whose address must be the entry's), udp://HOST:PORT, or sim://."""
    if uri == "sim://":
        return uri
    try:
        if uri.startswith("radio://"):
            if f"{parse_radio_uri(uri).address:010X}" != address:
                raise RegistryError(f"{where}: uri {uri} is not radio address {address}")
        elif uri.startswith("udp://"):
            parse_udp_uri(uri)
        else:
            raise RegistryError(f"{where}: uri {uri!r}: expected radio://..., udp://HOST:PORT or sim://")
    except UriError as e:
        raise RegistryError(f"{where}: {e}") from None
    return uri


def parse_entry(address: Any, d: Any, where: str) -> Crazyflie:
    addr = str(address).upper()
    if not _ADDRESS.fullmatch(addr):
        raise RegistryError(f"{where}: {address!r} is not a radio address (10 hex digits, e.g. E7E7E7E701)")
    if not isinstance(d, dict):
        raise RegistryError(f"{where}: expected a mapping with name, uri, student, area")
    extra = [k for k in d if k not in _ENTRY_KEYS]
    if extra:
        raise RegistryError(f"{where}.{extra[0]}: unknown key (known: {', '.join(_ENTRY_KEYS)})")
    if "name" not in d:
        raise RegistryError(f"{where}: no name")
    try:
        name = keys.check_name(d["name"])
    except keys.KeySpaceError as e:
        raise RegistryError(f"{where}.name: {e}") from None
    uri = d.get("uri") or default_uri(addr)
    if not isinstance(uri, str):
        raise RegistryError(f"{where}.uri: not a string")
    student = d.get("student") or ""
    if not isinstance(student, str) or len(student) > 64:
        raise RegistryError(f"{where}.student: a name of at most 64 characters")
    area = None
    if d.get("area") is not None:
        try:
            area = Area.from_mapping(d["area"], f"{where}.area")
        except AreaError as e:
            raise RegistryError(str(e)) from None
    slot = d.get("slot")
    if slot is not None and (isinstance(slot, bool) or not isinstance(slot, int)):
        raise RegistryError(f"{where}.slot: {slot!r} is not a time slot (0-{MAX_SLOTS - 1})")
    return Crazyflie(addr, name, check_uri(uri, addr, f"{where}.uri"), student, area, slot)


def check_slot_count(value: Any, where: str) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int):
        raise RegistryError(f"{where}: {value!r} is not a slot count (0-{MAX_SLOTS}; 0 = no slots)")
    try:
        check_slot_assignment(value, None, f"{where}: ")
    except ConfigError as e:
        raise RegistryError(str(e)) from None
    return value


class Registry:
    """Thread-safe; every change is saved to the file (when there is one) before it counts."""

    def __init__(self, entries: Iterable[Crazyflie] = (), path: str | Path | None = None,
                 slot_count: int | None = None) -> None:
        self.path = Path(path) if path is not None else None
        self.slot_count = slot_count   # the room's TWR time slots (None: the stations' own settings)
        self._lock = threading.RLock()
        self._by_address: dict[str, Crazyflie] = {}
        for e in entries:
            self._add(e)

    def _add(self, e: Crazyflie) -> None:
        if e.address in self._by_address:
            raise RegistryError(f"radio address {e.address} is registered twice")
        clash = self.find(e.name)
        if clash is not None:
            raise RegistryError(f"name {e.name} is taken by radio address {clash.address}")
        self._check_slot(e)
        self._by_address[e.address] = e

    def slot_of(self, e: Crazyflie) -> int | None:
        """The TWR time slot `e` ranges in, as its deck will take it; None without slots."""
        if not self.slot_count:
            return None
        return e.slot if e.slot is not None else int(e.address[-2:], 16) % self.slot_count

    def _check_slot(self, e: Crazyflie, replacing: Crazyflie | None = None) -> None:
        if e.slot is not None and not self.slot_count:
            raise RegistryError(f"{e.name}: slot {e.slot} needs the registry's slot count (slots: N)")
        try:  # the range the deck takes (the hosts' own rule)
            check_slot_assignment(self.slot_count, e.slot, f"{e.name}: ")
        except ConfigError as err:
            raise RegistryError(str(err)) from None
        mine = self.slot_of(e)
        if mine is None:
            return
        for other in self._by_address.values():
            if other is not replacing and other.address != e.address and self.slot_of(other) == mine:
                raise RegistryError(f"{e.name} and {other.name} would range in the same time slot {mine} of "
                                    f"{self.slot_count} and collide: give one of them another `slot:`")

    @classmethod
    def load(cls, path: str | Path) -> Registry:
        p = Path(path)
        try:
            data = load_yaml_file(p, "the registry") if p.exists() else {"crazyflies": {}}
        except InputFileError as e:
            raise RegistryError(str(e)) from None
        data = data or {}
        if not isinstance(data, dict) or set(data) - set(_FILE_KEYS):
            raise RegistryError(f"{p}: expected crazyflies: {{ADDRESS: {{name: ..., ...}}}} (and optionally slots: N)")
        table = data.get("crazyflies") or {}
        if not isinstance(table, dict):
            raise RegistryError(f"{p}: crazyflies: expected a mapping of radio address to entry")
        reg = cls((), p, check_slot_count(data.get("slots"), f"{p}: slots"))
        for addr, d in table.items():
            # YAML reads an all-digit address as a number: take it back as written
            entry = parse_entry(f"{addr:010d}" if isinstance(addr, int) else addr, d, f"{p}: crazyflies.{addr}")
            try:
                reg._add(entry)
            except RegistryError as err:
                raise RegistryError(f"{p}: {err}") from None
        return reg

    def save(self) -> None:
        if self.path is None:
            return
        table = {}
        for e in self.entries():
            d: dict[str, Any] = {"name": e.name, "uri": e.uri}
            if e.student:
                d["student"] = e.student
            if e.area is not None:
                d["area"] = e.area.to_mapping()
            if e.slot is not None:
                d["slot"] = e.slot
            table[e.address] = d
        data: dict[str, Any] = {"crazyflies": table}
        if self.slot_count is not None:
            data["slots"] = self.slot_count
        text = "# uwbloc classroom registry: Crazyflies by radio address (docs/classroom.md)\n" + \
            yaml.safe_dump(data, sort_keys=True, default_flow_style=None)
        write_private(self.path, text)

    def entries(self) -> list[Crazyflie]:
        with self._lock:
            return sorted(self._by_address.values(), key=lambda e: e.name)

    def names(self) -> list[str]:
        return [e.name for e in self.entries()]

    def find(self, name: str) -> Crazyflie | None:
        for e in self._by_address.values():
            if e.name == name:
                return e
        return None

    def get(self, name: str) -> Crazyflie:
        with self._lock:
            e = self.find(name)
        if e is None:
            raise RegistryError(f"no Crazyflie named {name!r} in the registry")
        return e

    def add(self, entry: Crazyflie) -> None:
        """Register a Crazyflie (and save); its address and name must be new."""
        with self._lock:
            self._add(entry)
            try:
                self.save()
            except OSError as err:
                del self._by_address[entry.address]
                raise RegistryError(f"cannot save the registry: {err.strerror}") from None

    def update(self, name: str, **changes: Any) -> Crazyflie:
        """Change an entry's student or area (and save)."""
        with self._lock:
            e = self.find(name)
            if e is None:
                raise RegistryError(f"no Crazyflie named {name!r} in the registry")
            new = replace(e, **changes)
            self._check_slot(new, replacing=e)
            self._by_address[e.address] = new
            try:
                self.save()
            except OSError as err:
                self._by_address[e.address] = e
                raise RegistryError(f"cannot save the registry: {err.strerror}") from None
        return new
