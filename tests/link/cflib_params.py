"""The Crazyflie's param and log services through a connected `CflibTransport`, for tests that
check what the simulated Crazyflie serves to cflib (the host pipeline itself uses the app
channel only)."""
from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from uwbloc.link.cflib_link import CflibTransport
from uwbloc.link.transport import LinkError

log = logging.getLogger(__name__)


def _params_ready(t: CflibTransport, timeout_s: float) -> Any:
    """The connection's cflib Crazyflie once its parameter values are downloaded."""
    cf = t.crazyflie
    deadline = time.monotonic() + timeout_s
    while not cf.param.is_updated:
        if time.monotonic() > deadline:
            raise LinkError(f"{t.uri}: parameter values not downloaded within {timeout_s:.1f} s")
        time.sleep(0.005)
    return cf


def set_param(t: CflibTransport, name: str, value: float, timeout_s: float = 2.0) -> str:
    """Write a parameter and wait for the Crazyflie's echo; returns the value it reports."""
    cf = _params_ready(t, timeout_s)
    echoed = threading.Event()
    got: list[str] = []

    def on_update(_name: str, v: str) -> None:
        got.append(v)
        echoed.set()

    group, _, pname = name.partition(".")
    cf.param.add_update_callback(group=group, name=pname, cb=on_update)
    try:
        try:
            cf.param.set_value(name, value)
        except KeyError:
            raise ValueError(f"no parameter {name!r} on {t.uri}") from None
        except AttributeError:
            raise ValueError(f"parameter {name!r} is read-only") from None
        if not echoed.wait(timeout_s):
            raise LinkError(f"{t.uri}: no confirmation of {name} = {value} within {timeout_s:.1f} s")
        return got[-1]
    finally:
        cf.param.remove_update_callback(group=group, name=pname, cb=on_update)


def get_param(t: CflibTransport, name: str, timeout_s: float = 2.0) -> str:
    """The value of a parameter as cflib last received it (a string, as cflib keeps it)."""
    cf = _params_ready(t, timeout_s)
    group, _, pname = name.partition(".")
    try:
        return str(cf.param.values[group][pname])
    except KeyError:
        raise ValueError(f"no parameter {name!r} on {t.uri}") from None


def log_names(t: CflibTransport) -> list[str]:
    """Every `group.name` in the Crazyflie's log TOC."""
    toc = t.crazyflie.log.toc
    return sorted(f"{g}.{n}" for g in toc.toc for n in toc.toc[g])


@dataclass(frozen=True)
class LogSample:
    timestamp_ms: int      # the Crazyflie's clock (24 bits, wraps every 4.66 h)
    values: dict[str, float]


class LogStream:
    """One started cflib log block; samples queue up until read."""

    def __init__(self, cf: Any, names: Sequence[str], period_ms: int) -> None:
        from cflib.crazyflie.log import LogConfig
        if not names:
            raise ValueError("a log block needs at least one variable")
        if period_ms % 10 or not 10 <= period_ms <= 2540:
            raise ValueError(f"log period {period_ms} ms: must be a multiple of 10 ms in 10..2540 "
                             "(the Crazyflie counts log periods in 10 ms steps)")
        self._samples: queue.Queue[LogSample] = queue.Queue(maxsize=10_000)
        self._errors: list[str] = []
        self._config = LogConfig(name="uwbloc", period_in_ms=period_ms)
        for n in names:
            self._config.add_variable(n)
        try:
            cf.log.add_config(self._config)
        except KeyError as e:
            raise ValueError(f"not in the log TOC: {e.args[0] if e.args else e}") from None
        except AttributeError as e:
            raise ValueError(f"log block rejected: {e}") from None
        self._config.data_received_cb.add_callback(self._on_data)
        self._config.error_cb.add_callback(lambda _conf, msg: self._errors.append(str(msg)))
        self._config.start()

    def _on_data(self, timestamp: int, data: dict[str, float], _conf: object) -> None:
        try:
            self._samples.put_nowait(LogSample(timestamp, dict(data)))
        except queue.Full:
            pass  # nobody reads: keep the oldest, drop the rest

    def get(self, timeout_s: float) -> LogSample | None:
        if self._errors:
            raise LinkError(f"log block failed: {self._errors[-1]}")
        try:
            return self._samples.get(timeout=timeout_s)
        except queue.Empty:
            return None

    def stop(self) -> None:
        try:
            self._config.stop()
            self._config.delete()
        except Exception as e:  # the link may already be gone
            log.debug("stopping log block: %s", e)


def start_log(t: CflibTransport, names: Sequence[str], period_ms: int) -> LogStream:
    """Start a log block: the Crazyflie sends these variables every period_ms (a multiple of
    10 ms, 10..2540). Read samples from the returned stream; stop it when done."""
    return LogStream(t.crazyflie, names, period_ms)
