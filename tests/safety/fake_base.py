"""A scripted base station behind a pseudo-terminal: it answers status requests as an idle base
station does and answers a start request with the readings a test gives it (impossible
distances, or readings that never end), to drive `uwbloc calibrate --port` through its real
serial code path."""
from __future__ import annotations

import itertools
import os
import select
import threading
import tty
from collections.abc import Callable, Iterable, Iterator

from uwbloc.protocol import (PROTO_VERSION, SPEC_HASH, BaseState, FrameReader, LocalizeEnd, SerialAnchorRange,
                             SerialLocalizeDone, SerialStartLocalize, SerialStatus, SerialStatusRequest, encode_frame)

#: (initiator, responder, distance_mm) for a start request's session.
Script = Callable[[SerialStartLocalize], Iterable[object]]


def pairs_at(distance_mm: Callable[[int, int], int], rangings: int = 5) -> Script:
    """Every ordered pair of the request's anchors ranged `rangings` times at distance_mm(i, j),
    then the final report (masks by index into the request's anchor list)."""
    def script(start: SerialStartLocalize) -> Iterator[object]:
        ids = list(start.anchor_ids[:start.anchor_count])
        mask = (1 << len(ids)) - 1
        for n, i in enumerate(ids):
            for j in ids:
                if i != j:
                    for k in range(rangings):
                        yield SerialAnchorRange(session=start.session, initiator=i, responder=j, index=k,
                                                distance_mm=distance_mm(i, j))
            yield SerialLocalizeDone(session=start.session, anchor=i, answered_mask=mask & ~(1 << n),
                                     missing_mask=0, end=LocalizeEnd.TURN)
        yield SerialLocalizeDone(session=start.session, anchor=ids[-1], answered_mask=mask, missing_mask=0,
                                 end=LocalizeEnd.COMPLETE)
    return script


def endless(start: SerialStartLocalize) -> Iterator[object]:
    """Readings of the session, forever (a base station gone wrong)."""
    a, b = start.anchor_ids[0], start.anchor_ids[1]
    for k in itertools.count():
        yield SerialAnchorRange(session=start.session, initiator=a, responder=b, index=k % 256, distance_mm=3000)


class FakeBase:
    def __init__(self, script: Script) -> None:
        self.script = script
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        self.path = os.ttyname(self._slave)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self) -> FakeBase:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=5)
        for fd in (self._master, self._slave):
            os.close(fd)

    def _send(self, msg: object) -> None:
        data = encode_frame(msg)  # type: ignore[arg-type]
        while data and not self._stop.is_set():
            _, w, _ = select.select([], [self._master], [], 0.05)
            if w:
                data = data[os.write(self._master, data):]

    def _run(self) -> None:
        reader = FrameReader()
        outgoing: Iterator[object] = iter(())
        while not self._stop.is_set():
            r, _, _ = select.select([self._master], [], [], 0.0)
            if r:
                for msg in reader.feed(os.read(self._master, 4096)):
                    if isinstance(msg, SerialStatusRequest):
                        self._send(SerialStatus(state=BaseState.IDLE, proto_version=PROTO_VERSION, spec_hash=SPEC_HASH))
                    elif isinstance(msg, SerialStartLocalize):
                        outgoing = iter(self.script(msg))
            nxt = next(outgoing, None)
            if nxt is None:
                self._stop.wait(0.01)
            else:
                self._send(nxt)
