"""The whole C side of the package (firmware core, simulator radios, EKF kernel) under
AddressSanitizer + UBSan: the extension is rebuilt with the sanitizers into a temporary
folder, put first on the `uwbloc` package path of a fresh Python that preloads the sanitizer
runtimes, and the tests that drive the C code run again there."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
REPORTS = ("ERROR: AddressSanitizer", "runtime error:", "SUMMARY: UndefinedBehaviorSanitizer")
SUITES = ["tests/core", "tests/estimate/test_est_rekf_kernel.py", "tests/estimate/test_est_localizer.py",
          "tests/sim/test_medium.py", "tests/firmware/test_dw1000_driver.py",
          "tests/firmware/test_dw1000_delayed_tx.py"]

pytestmark = pytest.mark.slow


def runtime(name: str) -> str:
    path = subprocess.run(["gcc", f"-print-file-name={name}"], capture_output=True, text=True,
                          check=True).stdout.strip()
    if not os.path.isabs(path):
        pytest.skip(f"gcc has no {name}")
    return path


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
def test_c_code_is_clean_under_asan_and_ubsan(tmp_path: Path) -> None:
    sys.path.insert(0, str(ROOT / "host" / "uwbloc" / "core"))
    try:
        import _build  # the package's own builder
    finally:
        sys.path.pop(0)
    pkg = tmp_path / "uwbloc"
    pkg.mkdir()
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        _build.make_ffi(sanitize=True, module_name="uwbloc._core").compile(tmpdir=str(tmp_path))
    finally:
        os.chdir(cwd)
    assert list(pkg.glob("_core*.so")), "the sanitized module was not built"
    suites = [s for s in SUITES if (ROOT / s).exists()]
    boot = (f"import sys, uwbloc; uwbloc.__path__.insert(0, {str(pkg)!r}); import uwbloc._core as c; "
            f"assert c.__file__.startswith({str(pkg)!r}), c.__file__; import pytest; "
            f"sys.exit(pytest.main(['-q', '-x', '-p', 'no:cacheprovider', *{suites!r}]))")
    env = dict(os.environ)
    env.update({"LD_PRELOAD": f"{runtime('libasan.so')} {runtime('libubsan.so')}",
                "ASAN_OPTIONS": "detect_leaks=0", "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1",
                "PYTHONMALLOC": "malloc"})
    r = subprocess.run([sys.executable, "-c", boot], cwd=ROOT, env=env, capture_output=True, text=True, timeout=900)
    out = r.stdout + r.stderr
    assert not any(x in out for x in REPORTS), out[-6000:]
    assert r.returncode == 0, out[-6000:]
    assert " passed" in r.stdout, out[-2000:]
    print(r.stdout.strip().splitlines()[-1])  # e.g. "107 passed in 20.1s" under the sanitizers
