"""The generated headers and the framing sources compile clean under the strict flags, for the
host and for the Cortex-M4F, define no writable data, and refuse a core of another version."""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from .proto_helpers import ARM, INCLUDE, SPEC, SRC, STRICT

from uwbloc_gen import emit_c, model  # noqa: E402  (path set up by proto_helpers)
from uwbloc.protocol import PROTO_VERSION  # noqa: E402

FRAMING_SOURCES = ["cobs.c", "crc16.c", "serial_frame.c"]
FRAMING_HEADERS = ["uwbloc/cobs.h", "uwbloc/crc16.h", "uwbloc/serial_frame.h"]
COMPILERS = {"gcc": ["gcc"], "arm": ARM}


def use_everything(spec: model.Spec, framing: bool = True) -> str:
    """A translation unit that instantiates every generated function (and the framing API), so
    -O2's flow analysis (maybe-uninitialized, array bounds) sees each one."""
    headers = ["uwbloc/proto/proto_common.h"] + [f"uwbloc/proto/proto_{ln}.h" for ln in spec.links]
    L = [f'#include "{h}"' for h in headers + (FRAMING_HEADERS if framing else [])]
    L += ["int use_all(uint8_t *buf, size_t len);", "int use_all(uint8_t *buf, size_t len)", "{",
          "\tint r = 0;"]
    for t in emit_c.C_TYPES:
        L += [f"\tproto_put_{t}(buf, ({emit_c.C_TYPES[t]})len);", f"\tr += (int)proto_get_{t}(buf);"]
    for e in spec.enums:
        L.append(f"\tr += proto_{e}_is_valid((int64_t)len);")
    for st in spec.structs.values():
        n = f"proto_{st.name}"
        L += ["\t{", f"\t\tstruct {n} s;", f"\t\tif ({n}_get(&s, buf) == UWBLOC_OK) {{",
              f"\t\t\tr += {n}_check(&s);", f"\t\t\t{n}_put(&s, buf);", "\t\t}", "\t}"]
    for m in spec.messages:
        n = f"proto_{m.name}"
        L += ["\t{", f"\t\tstruct {n} m;", f"\t\tif ({n}_decode(&m, buf, len) == UWBLOC_OK)",
              f"\t\t\tr += {n}_encode(&m, buf, len) + {n}_check(&m);", "\t}"]
    for ln in spec.links.values():
        n = f"proto_{ln.name}"
        L.append(f"\tr += {n}_peek_type(buf, len) + {n}_message_size(buf[0]) + {n}_crc_extra(buf[0]);")
        if ln.header:
            L += ["\t{", f"\t\tstruct proto_{ln.header.name} h;", f"\t\tr += {n}_peek_header(&h, buf, len);", "\t}"]
    if framing:
        L += ["\t{", "\t\tstruct serial_frame_rx rx;", "\t\tserial_frame_rx_init(&rx);",
              "\t\tr += serial_frame_rx_push(&rx, buf[0], buf, len);", "\t}"]
    L += ["\treturn r;", "}", ""]
    return "\n".join(L)


def _compile(cc: list[str], src: Path, out: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*cc, *STRICT, "-O2", f"-I{INCLUDE}", *extra, "-c", str(src), "-o", str(out)],
                          capture_output=True, text=True)


@pytest.fixture(scope="module")
def use_c(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("cbuild") / "use_all.c"
    path.write_text(use_everything(model.load(str(SPEC))))
    return path


@pytest.mark.slow
@pytest.mark.parametrize("compiler", COMPILERS)
def test_strict_compile_without_writable_data(compiler: str, use_c: Path, tmp_path: Path) -> None:
    cc = COMPILERS[compiler]
    if shutil.which(cc[0]) is None:
        pytest.skip(f"{cc[0]} not installed")
    nm = "arm-none-eabi-nm" if compiler == "arm" else "nm"
    for src in [use_c] + [SRC / s for s in FRAMING_SOURCES]:
        obj = tmp_path / (src.stem + ".o")
        res = _compile(cc, src, obj)
        assert res.returncode == 0 and not res.stderr, res.stderr
        symbols = subprocess.run([nm, str(obj)], capture_output=True, text=True, check=True).stdout
        writable = [ln for ln in symbols.splitlines() if ln.split()[-2:-1] and ln.split()[-2] in "bBdDcC"]
        assert not writable, writable  # no globals: all state lives in the caller's structs


def test_version_guard(tmp_path: Path) -> None:
    src = tmp_path / "guard.c"
    src.write_text('#include "uwbloc/proto/proto_common.h"\nint guard_ok(void);\nint guard_ok(void) { return '
                   'PROTO_VERSION; }\n')
    ok = _compile(["gcc"], src, tmp_path / "ok.o")
    assert ok.returncode == 0, ok.stderr
    same = _compile(["gcc"], src, tmp_path / "same.o", f"-DUWBLOC_CORE_EXPECTS_PROTO={PROTO_VERSION}")
    assert same.returncode == 0, same.stderr
    bad = _compile(["gcc"], src, tmp_path / "bad.o", "-DUWBLOC_CORE_EXPECTS_PROTO=999")
    assert bad.returncode != 0 and "UWBLOC_CORE_EXPECTS_PROTO" in bad.stderr and "#error" in bad.stderr


def test_headers_include_port_h_first() -> None:
    text = (INCLUDE / "uwbloc/proto/proto_common.h").read_text()
    includes = [ln for ln in text.splitlines() if ln.startswith("#include")]
    assert includes[0] == '#include "uwbloc/port.h"'
    assert text.index('#include "uwbloc/port.h"') < text.index("#if defined(UWBLOC_CORE_EXPECTS_PROTO)")
