"""Fixtures of the protocol tests."""
from __future__ import annotations

from typing import Any

import pytest

from .proto_helpers import golden


@pytest.fixture(scope="session")
def gold() -> dict[str, Any]:
    return golden()


@pytest.fixture(scope="session")
def core() -> Any:
    from uwbloc._core import ffi, lib

    if not hasattr(lib, "proto_app_distances_decode") or not hasattr(lib, "serial_frame_rx_push"):
        pytest.fail("uwbloc._core lacks the protocol or framing functions: rebuild the extension")
    return ffi, lib
