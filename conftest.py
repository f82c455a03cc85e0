"""The tests exercise this tree: `uwbloc` must be imported from its `host/` (an editable install,
`python3 -m pip install -e '.[test]'`), never from a stale installed copy. The session stops at
once otherwise."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

HOST_PACKAGE = Path(__file__).resolve().parent / "host" / "uwbloc"


def pytest_configure(config: pytest.Config) -> None:
    spec = importlib.util.find_spec("uwbloc")
    where = Path(spec.origin).resolve().parent if spec is not None and spec.origin else None
    if where != HOST_PACKAGE:
        raise pytest.UsageError(
            f"uwbloc is imported from {where or 'nowhere'}, not from this tree's {HOST_PACKAGE}: "
            "install the tree editable (python3 -m pip install -e '.[test]')")
