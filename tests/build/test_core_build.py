"""The portable core builds clean with the strict warning set on the host and for Cortex-M4,
keeps no writable globals, and CMake prints a per-object size report for the M4."""
from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
ARM = shutil.which("arm-none-eabi-gcc")
CMAKE = shutil.which("cmake")
needs_arm = pytest.mark.skipif(ARM is None, reason="arm-none-eabi-gcc missing: run tools/setup-toolchain.sh")
needs_cmake = pytest.mark.skipif(CMAKE is None, reason="cmake missing: run tools/setup-toolchain.sh")


def cmake_build(tmp: Path, *configure: str) -> str:
    subprocess.run([CMAKE, "-S", str(ROOT), "-B", str(tmp), *configure], check=True, capture_output=True, text=True)
    r = subprocess.run([CMAKE, "--build", str(tmp), "-j2"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout


def objects(tmp: Path) -> list[Path]:
    core = tmp / "CMakeFiles" / "uwbloc_core_obj.dir"
    objs = sorted(core.rglob("*.o")) + sorted(core.rglob("*.obj"))
    assert objs, f"no objects under {tmp}"
    return objs


def writable_symbols(nm: str, obj: Path) -> list[str]:
    """Symbols in writable sections. A const table of function pointers lands in
    .data.rel.ro on a position-independent host build: read-only once relocated, so allowed."""
    out = subprocess.run([nm, "--defined-only", "-f", "sysv", str(obj)], check=True, capture_output=True,
                         text=True).stdout
    bad = []
    for line in out.splitlines():
        cols = [c.strip() for c in line.split("|")]
        if len(cols) >= 7 and cols[2] in "bBdD" and cols[2] and not cols[6].startswith(".data.rel.ro"):
            bad.append(f"{cols[0]} ({cols[6]})")
    return bad


@needs_cmake
def test_host_build_is_warning_clean_and_has_no_writable_globals(tmp_path: Path) -> None:
    cmake_build(tmp_path)
    sources = sorted((ROOT / "firmware/common/src").glob("*.c"))
    objs = objects(tmp_path)
    assert len(objs) == len(sources)
    for obj in objs:
        assert writable_symbols("nm", obj) == [], obj.name


@needs_cmake
@needs_arm
def test_cortex_m4_build_reports_sizes_and_has_no_writable_globals(tmp_path: Path) -> None:
    out = cmake_build(tmp_path, f"-DCMAKE_TOOLCHAIN_FILE={ROOT / 'cmake/arm-none-eabi.cmake'}")
    rows = [line.split() for line in out.splitlines() if re.match(r"^\s*\d+\s+\d+\s+\d+\s+\d+\s+[0-9a-f]+\s+\S+", line)]
    names = {Path(r[5]).name for r in rows}
    for src in (ROOT / "firmware/common/src").glob("*.c"):
        assert any(n.startswith(src.name) for n in names), f"{src.name} missing from the size report"
    total = next(r for r in rows if r[5] == "(TOTALS)")
    text, data, bss = map(int, total[:3])
    assert data == 0 and bss == 0  # no state outside the callers' context structs
    assert 0 < text < 64 * 1024
    for obj in objects(tmp_path):
        assert writable_symbols("arm-none-eabi-nm", obj) == [], obj.name


@needs_arm
def test_each_source_compiles_alone_with_the_strict_flags_for_m4(tmp_path: Path) -> None:
    """Also what the Crazyflie app and the anchor image do: one object per file, -Werror."""
    flags = ["-std=c11", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wconversion", "-Wshadow",
             "-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16", "-Os",
             "-I", str(ROOT / "firmware/common/include")]
    for src in sorted((ROOT / "firmware/common/src").glob("*.c")):
        r = subprocess.run([ARM, *flags, "-c", str(src), "-o", str(tmp_path / (src.stem + ".o"))],
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
