"""The registry (seed 4.5): Crazyflies by radio address, unique names, persistent."""
from __future__ import annotations

from pathlib import Path

import pytest

from uwbloc.classroom.areas import Area
from uwbloc.classroom.registry import Crazyflie, Registry, RegistryError

GOOD = """crazyflies:
  E7E7E7E701: {name: cf1, student: Alice, area: {min: [0, 0, 0], max: [3, 3, 2]}}
  E7E7E7E702: {name: cf2, uri: radio://1/90/250K/E7E7E7E702}
  0000000003: {name: cf3, uri: udp://127.0.0.1:19850}
"""


def test_load_save_round_trip(tmp_path: Path) -> None:
    p = tmp_path / "reg.yaml"
    p.write_text(GOOD)
    reg = Registry.load(p)
    assert reg.names() == ["cf1", "cf2", "cf3"]
    assert reg.get("cf1").uri == "radio://0/80/2M/E7E7E7E701"
    assert reg.get("cf1").area == Area((0, 0, 0), (3, 3, 2))
    assert reg.get("cf3").address == "0000000003"
    reg.update("cf2", student="Bob", area=Area((1, 1, 0), (2, 2, 1)))
    again = Registry.load(p)
    assert again.get("cf2").student == "Bob" and again.get("cf2").area == Area((1, 1, 0), (2, 2, 1))
    assert again.entries() == reg.entries()


@pytest.mark.parametrize("text, needle", [
    ("crazyflies:\n  E7E7E7E701: {name: cf1}\n  E7E7E7E702: {name: cf1}\n", "taken"),
    ("crazyflies:\n  XYZ: {name: cf1}\n", "radio address"),
    ("crazyflies:\n  E7E7E7E701: {name: 'a b'}\n", "name"),
    ("crazyflies:\n  E7E7E7E701: {name: cf1, uri: radio://0/80/2M/E7E7E7E702}\n", "is not radio address"),
    ("crazyflies:\n  E7E7E7E701: {name: cf1, uri: ftp://x}\n", "expected radio"),
    ("crazyflies:\n  E7E7E7E701: {name: cf1, colour: red}\n", "unknown key"),
    ("crazyflies:\n  E7E7E7E701: {name: cf1, area: {min: [0, 0], max: [1, 1, 1]}}\n", "area"),
    ("crazyflies: [1, 2]\n", "mapping"),
    ("students: {}\n", "expected crazyflies"),
    ("slots: 4\ncrazyflies:\n  E7E7E7E701: {name: cf1}\n  E7E7E7E705: {name: cf2}\n", "same time slot 1 of 4"),
    ("slots: 4\ncrazyflies:\n  E7E7E7E701: {name: cf1, slot: 4}\n", "not one of the 4 slots"),
    ("crazyflies:\n  E7E7E7E701: {name: cf1, slot: 2}\n", "needs the registry's slot count"),
    ("slots: 99\ncrazyflies: {}\n", "not a slot count"),
    ("slots: 4\ncrazyflies:\n  E7E7E7E701: {name: cf1, slot: x}\n", "not a time slot"),
    ("crazyflies: {E7E7E7E701: {name: cf1}\n", "YAML"),
])
def test_bad_registries_are_named(tmp_path: Path, text: str, needle: str) -> None:
    p = tmp_path / "reg.yaml"
    p.write_text(text)
    with pytest.raises(RegistryError, match=needle):
        Registry.load(p)


def test_add_refuses_duplicates(tmp_path: Path) -> None:
    reg = Registry.load(tmp_path / "new.yaml")  # a missing file is an empty registry
    reg.add(Crazyflie("E7E7E7E701", "cf1", "radio://0/80/2M/E7E7E7E701"))
    with pytest.raises(RegistryError):
        reg.add(Crazyflie("E7E7E7E702", "cf1", "radio://0/80/2M/E7E7E7E702"))
    with pytest.raises(RegistryError):
        reg.update("cf9", student="x")
    assert Registry.load(tmp_path / "new.yaml").names() == ["cf1"]


def test_time_slots_by_address_or_by_entry(tmp_path: Path) -> None:
    """slots: N puts every Crazyflie in its radio address's slot (last byte modulo N, as the deck
    takes it) unless its entry names one; a change that would share a slot is refused and not saved."""
    p = tmp_path / "reg.yaml"
    p.write_text("slots: 4\ncrazyflies:\n  E7E7E7E701: {name: cf1}\n  E7E7E7E705: {name: cf2, slot: 2}\n"
                 "  E7E7E7E707: {name: cf3}\n")
    reg = Registry.load(p)
    assert [reg.slot_of(reg.get(n)) for n in ("cf1", "cf2", "cf3")] == [1, 2, 3]
    with pytest.raises(RegistryError, match="cf2 and cf1"):
        reg.update("cf2", slot=1)
    reg.update("cf2", slot=0)
    again = Registry.load(p)
    assert again.slot_count == 4 and again.get("cf2").slot == 0 and again.slot_of(again.get("cf2")) == 0
    assert Registry.load(tmp_path / "none.yaml").slot_of(Crazyflie("E7E7E7E701", "cf1", "sim://")) is None
