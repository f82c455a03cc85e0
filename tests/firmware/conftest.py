"""Fixtures of the firmware tests: DW1000 register models wired to the C driver."""
from __future__ import annotations

import pytest

from .dw1000_harness import Bus, callback_errors
from .dw1000_model import Air, Dw1000Model


@pytest.fixture(scope="session")
def core():  # type: ignore[no-untyped-def]
    from uwbloc._core import ffi, lib

    if not hasattr(lib, "dw1000_init"):
        pytest.fail("uwbloc._core was built without the DW1000 driver: rebuild the extension")
    return ffi, lib


@pytest.fixture
def air() -> Air:
    return Air()


@pytest.fixture
def radios(core, air):  # type: ignore[no-untyped-def]
    """make(name, **model_kwargs) -> Bus; every model must end the test without errors."""
    ffi, lib = core
    made: list[Bus] = []

    def make(name: str = "dw", **kw) -> Bus:  # type: ignore[no-untyped-def]
        bus = Bus(ffi, lib, Dw1000Model(name, air, **kw))
        made.append(bus)
        return bus

    callback_errors.clear()
    yield make
    errors = [e for b in made for e in b.model.errors] + callback_errors
    assert not errors, "register model rejected driver accesses:\n" + "\n".join(errors)
