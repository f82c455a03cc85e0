"""The test session refuses to run against any uwbloc but this tree's (root conftest.py)."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_a_uwbloc_from_elsewhere_stops_the_session(tmp_path: Path) -> None:
    stale = tmp_path / "site" / "uwbloc"
    stale.mkdir(parents=True)
    (stale / "__init__.py").write_text('__version__ = "0.0.1"\n')
    env = {**os.environ, "PYTHONPATH": str(tmp_path / "site")}
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "--collect-only", "-p", "no:cacheprovider",
                           "tests/test_tree.py"], cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0
    assert f"uwbloc is imported from {stale.resolve()}" in proc.stdout + proc.stderr
    ok = subprocess.run([sys.executable, "-m", "pytest", "-q", "--collect-only", "-p", "no:cacheprovider",
                         "tests/test_tree.py"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0, ok.stdout + ok.stderr


def test_readme_and_ci_run_the_same_commands() -> None:
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    commands = [line.strip() for line in readme.splitlines()
                if line.startswith("    ") and ("pytest" in line or "ruff" in line or "mypy" in line)]
    assert any("pip install -q -e '.[test]'" in c for c in commands)  # editable: the tests see this tree
    for command in commands:
        for part in command.split(" && "):
            assert part in ci, f"README's `{part}` is not what .ci/run runs"


def test_the_docs_cite_only_files_in_the_tree() -> None:
    """Every file a doc names is in the tree, except in a section that cites an upstream
    repository (a public source: its files are that repository's, not ours)."""
    import re

    upstream = re.compile(r"bitcraze|crazyflie-firmware|crazyflie-lib-python|crazyflie-clients-python|"
                          r"lps-node-firmware", re.IGNORECASE)
    present = {p.name for p in ROOT.rglob("*") if ".venv" not in p.parts and ".git" not in p.parts}
    docs = [ROOT / "README.md", ROOT / "ARCHITECTURE.md", *sorted((ROOT / "docs").glob("*.md"))]
    for doc in docs:
        for section in re.split(r"\n(?=#)", doc.read_text()):
            if upstream.search(section):
                continue
            for ref in re.findall(r"[\w./-]+\.(?:py|c|h|md)\b", section):
                name = ref.rstrip(".").rsplit("/", 1)[-1]
                assert name in present, f"{doc.name} cites {ref}, which is not in the tree"


def test_the_package_says_it_is_typed() -> None:
    from importlib import resources

    assert resources.files("uwbloc").joinpath("py.typed").is_file()
    assert 'uwbloc = ["data/*.yaml", "py.typed",' in (ROOT / "pyproject.toml").read_text()  # and it ships
