"""Build the portable firmware core (firmware/common) into the cffi extension `uwbloc._core`.

API mode: cffi compiles a C file that includes the real headers, so the declarations below are
checked by the compiler against firmware/common. `pip install` runs this through setup.py's
`cffi_modules`; `make_ffi(sanitize=True)` builds an ASan+UBSan variant for the tests.
"""
from __future__ import annotations

import os
from pathlib import Path

from cffi import FFI

ROOT = Path(__file__).resolve().parents[3]
COMMON = ROOT / "firmware" / "common"
HERE = Path(__file__).resolve().parent

WARNINGS = ["-std=c11", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wconversion", "-Wshadow"]
SANITIZERS = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer"]

# Each area of the core keeps its cffi declarations in `<area>_cdef.h` and any C glue it needs
# around Python callbacks in `<area>_glue.c`, all beside this file; the generated protocol
# declarations (proto_cdef.h) come first because the others use its types.


def core_sources(absolute: bool = False) -> list[str]:
    """Every C file of the portable core; relative to the current directory for setuptools
    (which wants relative paths), absolute for ffi.compile (which changes directory)."""
    files = sorted((COMMON / "src").glob("*.c"))
    if absolute:
        return [str(f) for f in files]
    out = []
    for f in files:
        try:
            out.append(os.path.relpath(f))
        except ValueError:  # another drive on Windows
            out.append(str(f))
    return out


def _ordered(pattern: str) -> list[Path]:
    files = sorted(HERE.glob(pattern))
    return sorted(files, key=lambda f: (not f.name.startswith("proto"), f.name))


def cdef_text() -> str:
    return "\n".join(f.read_text() for f in _ordered("*_cdef.h"))


def glue_text() -> str:
    # The glue is compiled by cffi beside its wrappers; it need not pass -pedantic -Wconversion.
    return "\n".join(['#include "uwbloc/core_all.h"'] + [f.read_text() for f in _ordered("*_glue.c")])


def make_ffi(sanitize: bool = False, module_name: str = "uwbloc._core", absolute: bool = False) -> FFI:
    ffibuilder = FFI()
    ffibuilder.cdef(cdef_text())
    flags = ["-std=c11", "-O2"]
    link: list[str] = []
    if sanitize:
        flags = ["-std=c11", "-O1", "-g"] + SANITIZERS
        link = SANITIZERS
    ffibuilder.set_source(
        module_name,
        glue_text(),
        sources=core_sources(absolute or sanitize),
        include_dirs=[str(COMMON / "include")],
        extra_compile_args=flags,
        extra_link_args=link,
    )
    return ffibuilder


ffi = make_ffi()

def rebuild_in_place() -> Path:
    """Development rebuild into host/uwbloc (what an editable install imports), replacing any
    other build of the module there so a stale one cannot shadow it."""
    from importlib.machinery import EXTENSION_SUFFIXES

    pkg = ROOT / "host" / "uwbloc"
    target = pkg / ("_core" + EXTENSION_SUFFIXES[0])
    built = Path(make_ffi(absolute=True).compile(tmpdir=str(ROOT / "build" / "cffi"), target=str(target)))
    for other in pkg.glob("_core*.so"):
        if other.resolve() != built.resolve():
            other.unlink()
    return built


if __name__ == "__main__":
    print(rebuild_in_place())
