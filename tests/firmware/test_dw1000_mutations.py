"""Mutation tests: the driver is rebuilt with one register address or header bit of
dw1000_regs.h changed, and the register model must catch it. This proves the model checks the
driver rather than agreeing with it (it has its own copy of the register map)."""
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


def _build(name: str, tmp: Path):  # type: ignore[no-untyped-def]
    cffi = pytest.importorskip("cffi")
    pattern, repl = MUTATIONS[name]
    regs = (INCLUDE / "uwbloc" / "dw1000_regs.h").read_text()
    mutated, n = re.subn(pattern, repl, regs)
    assert n == 1, f"mutation {name} no longer matches dw1000_regs.h"
    inc = tmp / "include" / "uwbloc"
    inc.mkdir(parents=True)
    (inc / "dw1000_regs.h").write_text(mutated)
    ffi = cffi.FFI()
    ffi.cdef(PRELUDE + (CORE_CDEF / "dw1000_cdef.h").read_text())
    module = f"_dw1000_mutant_{name}"
    ffi.set_source(module, (CORE_CDEF / "dw1000_glue.c").read_text(),
                   sources=[str(ROOT / "firmware" / "common" / "src" / "dw1000.c")],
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


@pytest.mark.parametrize("name", sorted(MUTATIONS))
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
