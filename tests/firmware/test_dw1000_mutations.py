"""Mutation tests: the driver is rebuilt with one register address or header bit of
dw1000_regs.h changed, or one step of its bring-up sequence in dw1000.c taken out, and the
register model must catch it. This proves the model checks the driver rather than agreeing with
it (it has its own copy of the register map, and the chip's rules of the reference driver)."""
from __future__ import annotations

import importlib.util
import re
import sys
from pathlib import Path

import pytest

from .dw1000_harness import PRELUDE, Bus, callback_errors
from .dw1000_model import Air, Dw1000Model

ROOT = Path(__file__).resolve().parents[2]
INCLUDE = ROOT / "firmware" / "common" / "include"
CORE_CDEF = ROOT / "host" / "uwbloc" / "core"

MUTATIONS = {
    # TX_ANTD moved onto the neighbouring (read-only) SYS_STATE file
    "tx_antd_address": (r"(#define DW1000_REG_TX_ANTD\s+)0x18u", r"\g<1>0x19u"),
    # LDE_RXANTD one octet off inside the sparse LDE_IF file
    "lde_rxantd_sub": (r"(#define DW1000_SUB_LDE_RXANTD\s+)0x1804u", r"\g<1>0x1805u"),
    # the extended-address bit of header octet 1 forgotten
    "header_ext_bit": (r"(#define DW1000_SPI_EXT\s+)0x80u", r"\g<1>0x00u"),
    # the write bit of header octet 0 wrong: every write becomes a read
    "header_write_bit": (r"(#define DW1000_SPI_WRITE\s+)0x80u", r"\g<1>0x00u"),
}

# Steps of dw1000_init() as Decawave's reference driver takes them (dw1000.c).
SEQUENCE_MUTATIONS = {
    # no EC_CTRL PLLLDT: the lock detector is not tuned, CPLOCK is not to be trusted
    "no_pll_lock_detect_tune": (r"\tDW1000_TRY\(dw1000_write_u8\(dev, DW1000_REG_EXT_SYNC, DW1000_SUB_EC_CTRL,\n"
                                r"\t+\s*\(uint8_t\)DW1000_EC_CTRL_PLLLDT\)\);\n", ""),
    # the OTP read on whatever clock the reset left (the PLL), not the crystal
    "no_crystal_before_otp": (r"(\t/\* After any reset the clocks are automatic again.*?\*/\n)"
                              r"\tDW1000_TRY\(dw1000_write_u8\(dev, DW1000_REG_PMSC, DW1000_SUB_PMSC_CTRL0,\n"
                              r"\t+\s*\(uint8_t\)DW1000_PMSC_CTRL0_SYSCLK_XTI\)\);\n", r"\g<1>"),
    # CPLOCK cleared before the wait: a latched event that already happened never comes back
    "cplock_cleared_before_wait": (r"(static int dw1000_pll_wait\(struct dw1000_dev \*dev\)\n\{\n)",
                                   r"\g<1>\tDW1000_TRY(dw1000_write_u32(dev, DW1000_REG_SYS_STATUS, 0u, "
                                   r"DW1000_SYS_STATUS_CPLOCK));\n"),
}


def _mutate(path: Path, pattern: str, repl: str, name: str) -> str:
    mutated, n = re.subn(pattern, repl, path.read_text(), flags=re.S)
    assert n == 1, f"mutation {name} no longer matches {path.name}"
    return mutated


def _build(name: str, tmp: Path):  # type: ignore[no-untyped-def]
    cffi = pytest.importorskip("cffi")
    inc = tmp / "include" / "uwbloc"
    inc.mkdir(parents=True)
    source = ROOT / "firmware" / "common" / "src" / "dw1000.c"
    if name in SEQUENCE_MUTATIONS:
        mutant = tmp / "dw1000.c"
        mutant.write_text(_mutate(source, *SEQUENCE_MUTATIONS[name], name))
        source = mutant
    else:
        pattern, repl = MUTATIONS[name]
        (inc / "dw1000_regs.h").write_text(_mutate(INCLUDE / "uwbloc" / "dw1000_regs.h", pattern, repl, name))
    ffi = cffi.FFI()
    ffi.cdef(PRELUDE + (CORE_CDEF / "dw1000_cdef.h").read_text())
    module = f"_dw1000_mutant_{name}"
    ffi.set_source(module, (CORE_CDEF / "dw1000_glue.c").read_text(),
                   sources=[str(source)],
                   include_dirs=[str(tmp / "include"), str(INCLUDE)],  # the mutant comes first
                   extra_compile_args=["-std=c11", "-O0"])
    so = ffi.compile(tmpdir=str(tmp), verbose=False)
    spec = importlib.util.spec_from_file_location(module, so)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[module] = mod
    spec.loader.exec_module(mod)
    return mod.ffi, mod.lib


def _exercise(ffi, lib) -> list[str]:  # type: ignore[no-untyped-def]
    """Initialise two radios and send one frame: what a mutant must not get through."""
    air = Air()
    callback_errors.clear()
    a = Bus(ffi, lib, Dw1000Model("a", air))
    b = Bus(ffi, lib, Dw1000Model("b", air, position=(2.0, 0, 0)))
    ok = a.init() == 0 and b.init() == 0
    if ok:
        lib.dw1000_rx_enable(b.dev, 0)
        lib.dw1000_tx_start(a.dev, b"frame", 5, 0)
        air.advance_us(2000)
        ok = b.irq() == [lib.RADIO_EVENT_PACKET_RECEIVED] and b.rx_frame() == b"frame"
        ok = ok and b.rx_timestamp() != 0
    return a.model.errors + b.model.errors + callback_errors + ([] if ok else ["exchange failed"])


@pytest.mark.parametrize("name", sorted(MUTATIONS) + sorted(SEQUENCE_MUTATIONS))
def test_model_catches_mutated_driver(name: str, tmp_path: Path) -> None:
    ffi, lib = _build(name, tmp_path)
    problems = _exercise(ffi, lib)
    assert problems, f"mutant {name} went unnoticed"


def test_unmutated_build_passes(tmp_path: Path) -> None:
    """The same harness on an unchanged copy: no false alarm (so the above is meaningful)."""
    MUTATIONS["none"] = (r"(#define DW1000_REG_TX_ANTD\s+)0x18u", r"\g<1>0x18u")
    try:
        ffi, lib = _build("none", tmp_path)
    finally:
        del MUTATIONS["none"]
    assert _exercise(ffi, lib) == []
