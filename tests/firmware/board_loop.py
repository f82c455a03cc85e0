"""The boards' main loops interleaved on the air's clock, for tests that put firmware engines on
DW1000 register models: a board services its radio's IRQ `irq_latency_us` after the line rises
(EXTI to the main loop, as on the STM32), gets its engine's timeout when its deadline passes, and
an optional host poll runs every period between events."""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, Protocol

from .dw1000_model import TICK_HZ, Air

NEVER = 2**64 - 1  # UWBLOC_NEVER: an engine with nothing to wait for


class Board(Protocol):
    bus: Any                  # the TimedBus of its DW1000 model
    deadline: int             # the engine's next timeout (us), NEVER for none
    irq_due: int | None       # air tick its pending IRQ is serviced at

    def deliver(self, event: int, now_us: int) -> None:
        """Hand the engine an event; it sets `deadline`."""


def ticks(us: float) -> int:
    return math.ceil(us * TICK_HZ / 1_000_000)


def run_boards(air: Air, boards: Sequence[Board], end_tick: int, *, irq_latency_us: float, timeout_event: int,
               every: tuple[float, Callable[[], None]] | None = None,
               on_irq: Callable[[Board], None] | None = None) -> None:
    """Run until air tick `end_tick`; `on_irq(board)` just before a board services its IRQ."""
    next_poll = air.now + ticks(every[0]) if every else None
    while True:
        for b in boards:
            if b.bus.model.irq_line and b.irq_due is None:
                b.irq_due = air.now + ticks(irq_latency_us)
        times = [t for t in [air.next_event(), next_poll] + [b.irq_due for b in boards] +
                 [ticks(b.deadline) for b in boards if b.deadline != NEVER] if t is not None]
        t = min(times, default=end_tick)
        if t > end_tick:
            air.run_until(end_tick)
            return
        air.run_until(t)
        for b in boards:
            if b.irq_due is not None and b.irq_due <= air.now:
                b.irq_due = None
                if on_irq is not None:
                    on_irq(b)
                for ev in b.bus.irq():
                    b.deliver(ev, air.now_us())
            if b.deadline != NEVER and ticks(b.deadline) <= air.now:
                b.deadline = NEVER
                b.deliver(timeout_event, air.now_us())
        if next_poll is not None and every is not None and next_poll <= air.now:
            every[1]()
            next_poll += ticks(every[0])
