from __future__ import annotations

import pytest

from uwbloc.scenario import load_scenario


@pytest.fixture(scope="session")
def default_scenario():  # type: ignore[no-untyped-def]
    return load_scenario("ideal")
