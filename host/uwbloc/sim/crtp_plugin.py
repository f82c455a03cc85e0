"""What the CRTP server serves, as one bundle, and the bundle for the deck's tag engine.

`tag_engine_plugin` turns a `TagEngine` (the deck firmware's ranging engine and distance table)
into an app-channel handler plus the log variables and parameters a real deck would publish:
log `uwbloc.rangings/failures/corrections/rate/seq` and `stabilizer.roll/pitch/yaw`, params
`uwbloc.threshold` (eq. 5.2 delta-d, mm) and `uwbloc.rho` (eq. 5.2 rho, 1/1000). A parameter
write changes the setting in place, as a firmware parameter on the table's config would: unlike
an app-channel CONFIG_SET it does not re-initialise the distance table (and its statistics).
"""
from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

from uwbloc.core.engines import TagEngine

from .crtp_toc import LogVar, ParamVar

AppHandler = Callable[[bytes, float], "bytes | None"]
#: (seq, t_ms, roll_deg, pitch_deg, yaw_deg) as TagEngine.handle_app takes it, or None.
AttitudeSource = Callable[[float], "tuple[int, int, float, float, float] | None"]


@dataclass(frozen=True)
class CrtpPlugin:
    handler: AppHandler
    log_vars: tuple[LogVar, ...] = ()
    params: tuple[ParamVar, ...] = ()


@dataclass
class _RateMeter:
    """Successful rangings per second over the last window_s, from a running total."""

    window_s: float = 1.0
    samples: deque[tuple[float, int]] = field(default_factory=deque)

    def rate(self, now: float, total: int) -> float:
        if self.samples and total < self.samples[-1][1]:
            self.samples.clear()  # the table was re-initialised (a new configuration)
        self.samples.append((now, total))
        while len(self.samples) > 2 and now - self.samples[1][0] >= self.window_s:
            self.samples.popleft()
        t0, n0 = self.samples[0]
        return (total - n0) / (now - t0) if now > t0 else 0.0


def tag_engine_plugin(engine: TagEngine, *, clock: Callable[[], float] = time.monotonic,
                      attitude: AttitudeSource | None = None,
                      before: Callable[[float], None] | None = None) -> CrtpPlugin:
    """Serve a tag engine. clock gives the engine's time in seconds (also passed to handler calls
    as now_s); attitude(now_s) supplies the onboard attitude; before(now_s), if given, runs
    first on every request (e.g. to advance a real-time simulation to now_s)."""

    def us(now_s: float) -> int:
        return round(now_s * 1e6)

    def handler(request: bytes, now_s: float) -> bytes:
        if before is not None:
            before(now_s)
        return engine.handle_app(request, us(now_s), attitude(now_s) if attitude is not None else None)

    def setting(name: str, limit: int) -> tuple[Callable[[], float], Callable[[float], None]]:
        # The table holds its settings once: what CONFIG reports and what every update uses.
        def get() -> float:
            return float(getattr(engine.ctx.table.cfg, name))

        def put(v: float) -> None:
            n = int(v)
            if not 0 <= n <= limit:
                raise ValueError(f"{name} = {n} is outside 0..{limit}")
            setattr(engine.ctx.table.cfg, name, n)
        return get, put

    def totals() -> tuple[int, int, int]:
        entries = engine.entries()
        return (sum(e.rangings for e in entries), sum(e.failures for e in entries),
                sum(e.corrections for e in entries))

    meter = _RateMeter()

    def rate() -> float:
        n, failed, _ = totals()
        return meter.rate(clock(), n - failed)

    def angle(i: int) -> Callable[[], float]:
        def get() -> float:
            a = attitude(clock()) if attitude is not None else None
            return float(a[2 + i]) if a is not None else 0.0
        return get

    log_vars = (
        LogVar("uwbloc.rangings", lambda: totals()[0], "uint32_t"),
        LogVar("uwbloc.failures", lambda: totals()[1], "uint32_t"),
        LogVar("uwbloc.corrections", lambda: totals()[2], "uint32_t"),
        LogVar("uwbloc.rate", rate, "float"),
        LogVar("uwbloc.seq", lambda: engine.ctx.table.seq, "uint8_t"),
        LogVar("stabilizer.roll", angle(0), "float"),
        LogVar("stabilizer.pitch", angle(1), "float"),
        LogVar("stabilizer.yaw", angle(2), "float"),
    )
    params = (
        ParamVar("uwbloc.threshold", *setting("threshold_mm", 0xFFFF), "uint16_t"),
        ParamVar("uwbloc.rho", *setting("rho_permille", 1000), "uint16_t"),
    )
    return CrtpPlugin(handler, log_vars, params)
