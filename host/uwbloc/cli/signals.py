"""Long-running commands stop the same way on Ctrl-C and on SIGTERM (a service manager's stop):
inside `terminate_as_interrupt()`, SIGTERM raises KeyboardInterrupt in the main thread."""
from __future__ import annotations

import signal
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any


def _raise(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


@contextmanager
def terminate_as_interrupt() -> Iterator[None]:
    previous = signal.signal(signal.SIGTERM, _raise)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
