"""The C decoders, encoders and framing under AddressSanitizer + UBSan, in a subprocess that
preloads the sanitizer runtimes into an ordinary Python."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from .proto_helpers import ROOT, load_build_module

pytestmark = pytest.mark.slow
REPORTS = ("ERROR: AddressSanitizer", "runtime error:", "ERROR: LeakSanitizer", "SUMMARY: UndefinedBehaviorSanitizer")


def _runtime(name: str) -> str:
    path = subprocess.run(["gcc", f"-print-file-name={name}"], capture_output=True, text=True,
                          check=True).stdout.strip()
    if not os.path.isabs(path):
        pytest.skip(f"gcc has no {name}")
    return path


@pytest.fixture(scope="module")
def asan_module(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("asan")
    build = load_build_module()
    cwd = os.getcwd()
    os.chdir(tmp)  # cffi compiles inside tmpdir; the builder's relative source paths must resolve there
    try:
        build.make_ffi(sanitize=True, module_name="_core_asan").compile(tmpdir=str(tmp))
    finally:
        os.chdir(cwd)
    return tmp


def _run(module_dir: Path, mode: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ)
    env.update({
        "LD_PRELOAD": f"{_runtime('libasan.so')} {_runtime('libubsan.so')}",
        "ASAN_OPTIONS": "detect_leaks=0:abort_on_error=0",
        "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1",
        "PYTHONMALLOC": "malloc",  # every buffer its own malloc block, so overreads hit a redzone
        "PYTHONPATH": os.pathsep.join([str(module_dir), str(ROOT), str(ROOT / "host"), env.get("PYTHONPATH", "")]),
    })
    return subprocess.run([sys.executable, str(Path(__file__).with_name("asan_driver.py")), "_core_asan", mode],
                          capture_output=True, text=True, env=env, cwd=ROOT, timeout=600)


def test_sanitized_decoders_and_framing(asan_module: Path) -> None:
    res = _run(asan_module, "fuzz")
    out = res.stdout + res.stderr
    assert not any(r in out for r in REPORTS), out[-4000:]
    assert res.returncode == 0, out[-4000:]
    assert "OK " in res.stdout


def test_sanitizer_catches_an_overread(asan_module: Any) -> None:
    """Without this, a silent sanitizer setup would make the test above pass vacuously."""
    res = _run(asan_module, "canary")
    assert res.returncode != 0 and "heap-buffer-overflow" in res.stderr, res.stderr[-2000:]
