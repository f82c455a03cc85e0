"""The host decodes an app_distances reply every 15 ms, so every parser must be construct's
compiled one (`uwbloc bench` measures the gain against the plain parser in the same run)."""
from __future__ import annotations

from construct import Compiled

import uwbloc.protocol as proto
from uwbloc.protocol import generated


def test_message_structs_are_compiled() -> None:
    for link in proto.MESSAGES.values():
        for cls in link.values():
            assert isinstance(getattr(generated, f"_CS_{cls.NAME.upper()}"), Compiled), cls.NAME

