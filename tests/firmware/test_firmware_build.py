"""The firmware images build with the strict warning set, fit their budgets, and the portable
core keeps no writable globals (all state in context structs, so several radios coexist)."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
COMMON = ROOT / "firmware" / "common"
ANCHOR = ROOT / "firmware" / "anchor"
DECK = ROOT / "firmware" / "crazyflie_deck"
ARM_GCC = shutil.which("arm-none-eabi-gcc")
ARM_FLAGS = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"]
STRICT = ["-std=c11", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wconversion", "-Wshadow"]
JOBS = f"-j{os.cpu_count() or 2}"

needs_arm = pytest.mark.skipif(ARM_GCC is None, reason="arm-none-eabi-gcc not installed "
                               "(Debian: gcc-arm-none-eabi libnewlib-arm-none-eabi)")


def _size(path: Path) -> tuple[int, int, int]:
    out = subprocess.run(["arm-none-eabi-size", str(path)], check=True, capture_output=True,
                         text=True).stdout.splitlines()
    text, data, bss = (int(x) for x in out[1].split()[:3])
    return text, data, bss


def _make(directory: Path, *args: str) -> str:
    r = subprocess.run(["make", JOBS, "-C", str(directory), *args], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout


@needs_arm
@pytest.mark.parametrize("role", ["anchor", "base", "tdoa"])
def test_anchor_image_builds_within_budget(role: str, tmp_path: Path) -> None:
    out = _make(ANCHOR, f"ROLE={role}", f"BUILD={tmp_path}")
    elf = tmp_path / f"uwbloc-{role}.elf"
    for ext in (".elf", ".bin", ".hex"):
        assert elf.with_suffix(ext).stat().st_size > 0
    assert "budget: text" in out  # the Makefile's own size report and check ran
    text, data, bss = _size(elf)
    assert text <= 32 * 1024, f"text {text}"
    assert data + bss <= 8 * 1024, f"RAM {data + bss} (the stack is counted in bss)"
    # the binary starts with the vector table: initial SP in SRAM, reset handler in flash (Thumb)
    image = elf.with_suffix(".bin").read_bytes()
    sp, reset = int.from_bytes(image[0:4], "little"), int.from_bytes(image[4:8], "little")
    assert 0x20000000 < sp <= 0x20018000 and sp % 8 == 0
    assert 0x08000000 <= reset < 0x08080000 and reset & 1


@needs_arm
def test_anchor_address_override_is_checked(tmp_path: Path) -> None:
    _make(ANCHOR, "ADDR=0", f"BUILD={tmp_path}")  # anchor ids are the Crazyflie's: 0-255
    _make(ANCHOR, "ADDR=255", f"BUILD={tmp_path}")
    r = subprocess.run(["make", "-C", str(ANCHOR), "ADDR=256", f"BUILD={tmp_path}"],
                       capture_output=True, text=True)
    assert r.returncode != 0 and "ADDR must be an anchor id" in r.stdout + r.stderr


@needs_arm
def test_tdoa_role_takes_its_cycle_from_the_build_and_checks_it(tmp_path: Path) -> None:
    out = _make(ANCHOR, "ROLE=tdoa", "SLOTS=16", "SLOT_US=900", "SLOT=15", "ADDR=40", f"BUILD={tmp_path}")
    assert "budget: text" in out
    flags = (tmp_path / "flags").read_text()
    for d in ("-DUWBLOC_ROLE_TDOA=1", "-DUWBLOC_TDOA_SLOTS=16", "-DUWBLOC_TDOA_SLOT_US=900", "-DUWBLOC_TDOA_SLOT=15",
              "-DUWBLOC_ANCHOR_ADDR=40"):
        assert d in flags
    # the TDoA anchor's engine is in the image, the TWR responder's is not
    syms = subprocess.run(["arm-none-eabi-nm", str(tmp_path / "uwbloc-tdoa.elf")], check=True, capture_output=True,
                          text=True).stdout
    assert "tdoa_anchor_on_event" in syms and "dw1000_ops_tx_start_at" in syms
    assert "anchor_engine_on_event" not in syms
    for bad, message in ((("SLOTS=33",), "SLOTS must be 1..32"), (("SLOTS=16", "SLOT_US=1000"), "a cycle of at most"),
                         (("SLOTS=4", "SLOT=4"), "SLOT must be below SLOTS")):
        r = subprocess.run(["make", "-C", str(ANCHOR), "ROLE=tdoa", *bad, f"BUILD={tmp_path / 'bad'}"],
                           capture_output=True, text=True)
        assert r.returncode != 0 and message in r.stdout + r.stderr, bad
    r = subprocess.run(["make", "-C", str(ANCHOR), "ROLE=tdma"], capture_output=True, text=True)
    assert r.returncode != 0 and "ROLE must be anchor, base or tdoa" in r.stdout + r.stderr


@needs_arm
def test_deck_app_compiles_against_the_declared_upstream_api(tmp_path: Path) -> None:
    out = _make(DECK, "check-stubs", f"STUB_BUILD={tmp_path}")
    objs = sorted(tmp_path.rglob("*.o"))
    sources = sorted((DECK / "src").rglob("*.c"))
    assert len(objs) == len(sources) >= 7
    total = re.search(r"^\s*(\d+)\s+(\d+)\s+(\d+).*\(TOTALS\)", out, re.M)
    assert total, out
    assert int(total.group(1)) <= 16 * 1024, f"deck app text {total.group(1)}"


def test_deck_app_configuration() -> None:
    config = (DECK / "app-config").read_text()
    assert "CONFIG_APP_ENABLE=y" in config
    assert re.search(r"^# CONFIG_DECK_LOCO is not set$", config, re.M)
    assert re.search(r"^CONFIG_APP_STACKSIZE=\d+$", config, re.M)
    assert re.search(r"^CONFIG_APP_PRIORITY=\d+$", config, re.M)
    makefile = (DECK / "Makefile").read_text()
    assert "CRAZYFLIE_BASE ?= ../../crazyflie-firmware" in makefile
    assert "$(CRAZYFLIE_BASE)/tools/make/oot.mk" in makefile
    src = (DECK / "src" / "uwbloc_deck.c").read_text()
    assert re.search(r"\.vid = UWBLOC_DECK_VID", src) and "#define UWBLOC_DECK_VID 0xBC" in src
    assert "#define UWBLOC_DECK_PID 0x06" in src
    # check-stubs compiles every wrapper it finds; the real (Kbuild) build only those it lists
    wrappers = {p.stem for p in (DECK / "src" / "core").glob("*.c")}
    listed = set(re.findall(r"^obj-y \+= (\w+)\.o$", (DECK / "src" / "core" / "Kbuild").read_text(), re.M))
    assert wrappers == listed
    # both modes: the TDoA listener's sources are in, and the app serves through the tag node
    assert {"uwbloc_tag_node", "uwbloc_tdoa_tag", "uwbloc_tdoa_clock", "uwbloc_tdoa_table", "uwbloc_tdoa_app"} <= listed
    assert "tag_node_handle(" in src and "tag_node_on_event(" in src


def _core_objects(cc: str, flags: list[str], out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    objs = []
    for src in sorted((COMMON / "src").glob("*.c")):
        obj = out / (src.stem + ".o")
        subprocess.run([cc, *flags, *STRICT, "-Os", "-fno-common", "-I", str(COMMON / "include"),
                        "-c", str(src), "-o", str(obj)], check=True)
        objs.append(obj)
    return objs


WRITABLE = re.compile(r"^\.(s?data|s?bss|tbss|tdata)(\.(?!rel\.ro).*)?$|^\*COM\*$")


def _writable_symbols(objdump: str, paths: list[Path]) -> list[str]:
    """Symbols placed in .data, .bss or COMMON, by section name (objdump -t) rather than nm's
    letter: a host PIE build puts a const table of function pointers in .data.rel.ro, which nm
    also calls 'd' although it is read-only after relocation."""
    found = []
    for obj in paths:
        table = subprocess.run([objdump, "-t", str(obj)], check=True, capture_output=True,
                               text=True).stdout
        for line in table.splitlines():
            m = re.match(r"^[0-9a-f]+\s.{7}\s(\S+)\s+[0-9a-f]+\s+(\S+)$", line)
            if m and WRITABLE.match(m.group(1)) and m.group(2) != m.group(1):
                found.append(f"{obj.name}: {m.group(1)} {m.group(2)}")
    return found


@pytest.mark.parametrize("toolchain", ["host", "arm"])
def test_core_objects_have_no_writable_globals(toolchain: str, tmp_path: Path) -> None:
    if toolchain == "arm" and ARM_GCC is None:
        pytest.skip("arm-none-eabi-gcc not installed")
    cc, objdump, flags = ("gcc", "objdump", []) if toolchain == "host" else (
        "arm-none-eabi-gcc", "arm-none-eabi-objdump", ARM_FLAGS)
    # a canary with the two kinds of globals the rule forbids: the check must see both
    canary = tmp_path / "canary.c"
    canary.write_text("static int counter; int total = 1; void touch(void) { counter += total; }\n")
    subprocess.run([cc, *flags, "-Os", "-fno-common", "-c", str(canary), "-o",
                    str(tmp_path / "canary.o")], check=True)
    assert len(_writable_symbols(objdump, [tmp_path / "canary.o"])) == 2

    objs = _core_objects(cc, flags, tmp_path / "core")
    assert any(o.stem == "dw1000" for o in objs)
    offenders = _writable_symbols(objdump, objs)
    assert not offenders, "writable globals in the core:\n" + "\n".join(offenders)
