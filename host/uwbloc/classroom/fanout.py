"""Poses to controllers: callbacks, and iterators that never hold the stream back (a consumer
slower than the stream loses the oldest poses, never the newest)."""
from __future__ import annotations

import queue
import threading
from collections.abc import Callable, Iterator
from typing import Generic, TypeVar

T = TypeVar("T")


class Fanout(Generic[T]):
    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._callbacks: list[Callable[[T], None]] = []
        self._queues: list[queue.Queue[T]] = []
        self._closed = threading.Event()

    def on_item(self, callback: Callable[[T], None]) -> None:
        """callback(item) for every item, on the publisher's thread: keep it short."""
        with self._lock:
            self._callbacks.append(callback)

    def items(self, timeout_s: float | None = None, maxsize: int = 256) -> Iterator[T]:
        """Every item from now on; stops after timeout_s without one (None: never) or at close()."""
        q: queue.Queue[T] = queue.Queue(maxsize)
        with self._lock:
            self._queues.append(q)
        try:
            while not self._closed.is_set():
                try:
                    yield q.get(timeout=timeout_s if timeout_s is not None else 0.5)
                except queue.Empty:
                    if timeout_s is not None:
                        return
        finally:
            with self._lock:
                self._queues.remove(q)

    def publish(self, item: T) -> None:
        with self._lock:
            callbacks, queues = list(self._callbacks), list(self._queues)
        for cb in callbacks:
            cb(item)
        for q in queues:
            if q.full():
                try:
                    q.get_nowait()
                except queue.Empty:
                    pass
            try:
                q.put_nowait(item)
            except queue.Full:  # another publisher refilled it in between: this item goes
                pass

    def close(self) -> None:
        self._closed.set()
