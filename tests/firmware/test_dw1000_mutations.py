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

from .delayed_tx_checks import all_problems as delayed_tx_problems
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

# The delayed-TX path (tx_start_at): each must fail some case of delayed_tx_checks.py.
DELAYED_MUTATIONS = {
    # DX_TIME on the reserved file next to it
    "dx_time_address": (r"(#define DW1000_REG_DX_TIME\s+)0x0Au", r"\g<1>0x0Bu"),
    # TXDLYS one bit off (bit 3, CANSFCS): the frame goes at once
    "txdlys_bit": (r"(#define DW1000_SYS_CTRL_TXDLYS\s+)\(1u << 2\)", r"\g<1>(1u << 3)"),
    # HPDWARN one bit off (bit 26, RXSFDTO): a late start is not seen
    "hpdwarn_bit": (r"(#define DW1000_SYS_STATUS_HPDWARN\s+)\(1u << 27\)", r"\g<1>(1u << 26)"),
}
DELAYED_SEQUENCE_MUTATIONS = {
    # no lead check before the command: a start too close for the transmitter's power-up
    "no_lead_check": (r"\tif \(lead >= DW1000_TX_HALF_PERIOD \|\| lead < DW1000_TX_MIN_LEAD_TICKS\)\n"
                      r"\t\treturn dw1000_tx_late\(dev\);\n", ""),
    # HPDWARN seen but the pending transmission not cancelled: it leaves 17 s later
    "no_trxoff_on_hpdwarn": (r"(\tif \(status & DW1000_SYS_STATUS_HPDWARN\) \{\n)"
                             r"\t\tDW1000_TRY\(dw1000_trx_off\(dev\)\);\n", r"\g<1>"),
    # a transmission still waiting for its time is not stopped before the next is loaded
    "pending_tx_not_stopped": (r"if \(dev->rx_on \|\| dev->tx_on\)", "if (dev->rx_on)"),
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
    sequence = SEQUENCE_MUTATIONS | DELAYED_SEQUENCE_MUTATIONS
    if name in sequence:
        mutant = tmp / "dw1000.c"
        mutant.write_text(_mutate(source, *sequence[name], name))
        source = mutant
    else:
        pattern, repl = (MUTATIONS | DELAYED_MUTATIONS)[name]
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


@pytest.mark.parametrize("name", sorted(DELAYED_MUTATIONS) + sorted(DELAYED_SEQUENCE_MUTATIONS))
def test_delayed_tx_cases_catch_mutated_driver(name: str, tmp_path: Path) -> None:
    ffi, lib = _build(name, tmp_path)
    problems = delayed_tx_problems(ffi, lib)
    assert problems, f"mutant {name} went unnoticed"


def test_unmutated_build_passes(tmp_path: Path) -> None:
    """The same harnesses on an unchanged copy: no false alarm (so the above is meaningful)."""
    MUTATIONS["none"] = (r"(#define DW1000_REG_TX_ANTD\s+)0x18u", r"\g<1>0x18u")
    try:
        ffi, lib = _build("none", tmp_path)
    finally:
        del MUTATIONS["none"]
    assert _exercise(ffi, lib) == []
    assert delayed_tx_problems(ffi, lib) == []
