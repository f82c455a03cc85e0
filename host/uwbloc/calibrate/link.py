"""The host's side of the base-station serial link (pyserial): status, then one self-localization
sequence, its readings collected as they arrive.

Bytes go through `uwbloc.protocol.FrameReader`, which skips and counts garbage, truncated frames
and CRC errors and resynchronises on the next 0x00; only a missing or vanished port, a refusal by
the base station, or its silence ends the run, each as a one-line CalibrationError."""
from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import serial

from uwbloc.protocol import (MAX_ANCHORS, PROTO_VERSION, SPEC_HASH, BaseState, ErrorCode, FrameReader, FrameStats,
                             LocalizeEnd, SerialAnchorRange, SerialError, SerialLocalizeDone, SerialStartLocalize,
                             SerialStatus, SerialStatusRequest, SerialType, encode_frame)

from .errors import CalibrationError
from .pairs import Reading

READ_CHUNK_S = 0.05  # one read() waits at most this long: progress and timeouts stay responsive


def ids_of(mask: int, anchor_ids: tuple[int, ...]) -> tuple[int, ...]:
    """The anchors a report's mask names: bit i is the request's anchor_ids[i]."""
    return tuple(a for i, a in enumerate(anchor_ids) if mask >> i & 1)


@dataclass(frozen=True)
class LocalizeRequest:
    session: int
    anchor_ids: tuple[int, ...]  # strictly ascending: the order of the turns, and of every mask's bits
    rangings: int = 20
    pair_timeout_ms: int = 50
    idle_timeout: float | None = None  # None: idle_timeout_s below
    timeout: float | None = None       # None: deadline_s below

    def __post_init__(self) -> None:
        ids = self.anchor_ids
        if not 1 <= len(ids) <= MAX_ANCHORS or list(ids) != sorted(set(ids)):
            raise ValueError(f"anchor_ids must be 1-{MAX_ANCHORS} ascending ids without repeats, not {ids}")

    def start_message(self) -> SerialStartLocalize:
        ids = self.anchor_ids
        return SerialStartLocalize(session=self.session, rangings=self.rangings, anchor_count=len(ids),
                                   anchor_ids=ids + (0,) * (MAX_ANCHORS - len(ids)),
                                   pair_timeout_ms=self.pair_timeout_ms)

    @property
    def idle_timeout_s(self) -> float:
        """How long the base station may stay silent: longer than its own give-up time (each
        absent anchor costs a pair timeout per holder and some token retries), plus slack."""
        if self.idle_timeout is not None:
            return self.idle_timeout
        return 2 * len(self.anchor_ids) * (self.pair_timeout_ms * 1e-3 + 0.02) + 5.0


    @property
    def deadline_s(self) -> float:
        """How long a whole sequence may take, however busy the base station is: twice the worst
        case of the firmware's limits (a pair ends after 3 x rangings exchanges of at most
        WORST_EXCHANGE_S each; every turn costs a token hand-over and a pair timeout), plus slack."""
        if self.timeout is not None:
            return self.timeout
        n = len(self.anchor_ids)
        worst = n * (n - 1) * 3 * self.rangings * WORST_EXCHANGE_S + n * (self.pair_timeout_ms * 1e-3 + 0.1)
        return 2 * worst + 10.0


#: One exchange of the localize engine at its slowest: PING, ANSWER, FINAL, REPORT each waiting
#: out the 2 ms reply timeout, then the reading's report to the base station.
WORST_EXCHANGE_S = 0.01

# After this much silence the host asks the base station how it is: a sequence whose final
# report was lost on the line shows as IDLE, a start request that was lost too.
STATUS_AFTER_S = 1.0
START_TRIES = 3


@dataclass
class LocalizeRun:
    """What one sequence delivered."""
    request: LocalizeRequest
    readings: list[Reading] = field(default_factory=list)
    failed: int = 0                                            # readings of 0 (failed rangings)
    turns: dict[int, SerialLocalizeDone] = field(default_factory=dict)  # anchor -> its end-of-turn report
    final: SerialLocalizeDone | None = None
    final_lost: bool = False  # the sequence ended but its final report did not arrive intact
    frames: FrameStats = field(default_factory=FrameStats)
    wall_s: float = 0.0

    @property
    def expected(self) -> int:
        n = len(self.request.anchor_ids)
        return n * (n - 1) * self.request.rangings

    @property
    def gave_up(self) -> bool:
        """The base station ended the sequence on silence (the token was lost after some turns;
        giving up with nobody answering is simply nobody there)."""
        return self.final is not None and self.final.end == LocalizeEnd.GAVE_UP and self.final.answered_mask != 0

    @property
    def missing(self) -> tuple[int, ...]:
        """Anchors of the request that did not take part: as the base station names them, or,
        without its final report, those whose end-of-turn report and readings never came."""
        if self.final is not None:
            return ids_of(self.final.missing_mask, self.request.anchor_ids)
        heard = set(self.turns) | {r.initiator for r in self.readings} | {r.responder for r in self.readings}
        return tuple(a for a in self.request.anchor_ids if a not in heard)


class BaseStationLink:
    def __init__(self, port: serial.SerialBase, name: str) -> None:
        self.port, self.name = port, name
        self.reader = FrameReader()

    @classmethod
    def open(cls, path: str, baudrate: int = 115200) -> BaseStationLink:
        try:
            port = serial.Serial(path, baudrate=baudrate, timeout=READ_CHUNK_S, write_timeout=2.0)
        except (serial.SerialException, OSError, ValueError) as e:
            raise CalibrationError(f"{path}: cannot open the serial port ({_reason(e)})") from None
        link = cls(port, path)
        try:
            port.reset_input_buffer()  # whatever a previous session left in the driver
        except (serial.SerialException, OSError) as e:
            link.close()
            raise CalibrationError(f"{path}: the serial port does not work ({_reason(e)})") from None
        return link

    def close(self) -> None:
        try:
            self.port.close()
        except (serial.SerialException, OSError):
            pass

    def __enter__(self) -> BaseStationLink:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def send(self, msg: object) -> None:
        try:
            self.port.write(encode_frame(msg))  # type: ignore[arg-type]
            self.port.flush()
        except (serial.SerialException, OSError) as e:
            raise CalibrationError(f"{self.name}: the serial port went away ({_reason(e)})") from None

    def read(self) -> list[object]:
        """The messages complete after one read of at most READ_CHUNK_S."""
        try:
            waiting = self.port.in_waiting
            data = self.port.read(max(1, waiting))
        except (serial.SerialException, OSError) as e:
            raise CalibrationError(f"{self.name}: the serial port went away ({_reason(e)})") from None
        return list(self.reader.feed(data)) if data else []

    def status(self, timeout_s: float = 1.0, tries: int = 3) -> SerialStatus:
        for _ in range(tries):
            self.send(SerialStatusRequest())
            end = time.monotonic() + timeout_s
            while time.monotonic() < end:
                for m in self.read():
                    if isinstance(m, SerialStatus):
                        return m
        s = self.reader.stats
        hint = (f"; {s.crc} frames failed their CRC: a base station built from another protocol version?"
                if s.crc else "")
        raise CalibrationError(f"{self.name}: no status from the base station after {tries} requests{hint}")

    def check_ready(self) -> SerialStatus:
        st = self.status()
        if st.proto_version != PROTO_VERSION or st.spec_hash != SPEC_HASH:
            raise CalibrationError(f"{self.name}: the base station speaks protocol version {st.proto_version} "
                                   f"(spec 0x{st.spec_hash:08x}), this host {PROTO_VERSION} (0x{SPEC_HASH:08x})")
        if st.state == BaseState.FAULT:
            raise CalibrationError(f"{self.name}: the base station reports a radio fault (its DW1000 does not start)")
        if st.state == BaseState.LOCALIZING:
            raise CalibrationError(f"{self.name}: the base station is busy with another self-localization")
        return st

    def localize(self, req: LocalizeRequest, on_progress: Callable[[LocalizeRun], None] | None = None) -> LocalizeRun:
        """Start the sequence and collect until the base station's final report (or, if that
        report is lost, until the base station says it is idle again)."""
        run = LocalizeRun(req, frames=self.reader.stats)
        t0 = time.monotonic()
        start = req.start_message()
        self.send(start)
        starts = 1
        last = asked = t0  # last frame of the session; last status request
        while run.final is None and not run.final_lost:
            heard = len(run.readings) + len(run.turns) + run.failed
            for m in self.read():
                if isinstance(m, SerialStatus) and m.state == BaseState.IDLE:
                    if heard:  # it is over, and its final report went missing on the line
                        run.final_lost = True
                    elif starts < START_TRIES:  # our request went missing
                        self.send(start)
                        starts += 1
                    else:
                        raise CalibrationError(f"{self.name}: the base station does not start the sequence "
                                               f"({starts} requests)")
                else:
                    self._take(run, m)
            now = time.monotonic()
            if len(run.readings) + len(run.turns) + run.failed > heard or run.final is not None:
                last = now
            if on_progress is not None:
                on_progress(run)
            if now - last > STATUS_AFTER_S and now - asked > STATUS_AFTER_S:
                self.send(SerialStatusRequest())
                asked = now
            if now - t0 > req.deadline_s:
                raise CalibrationError(
                    f"{self.name}: the base station is still sending after {req.deadline_s:.0f} s, longer than "
                    f"{len(req.anchor_ids)} anchors x {req.rangings} rangings can take ({len(run.readings)} readings, "
                    f"{run.expected} expected); --timeout S to wait longer")
            if run.final is None and not run.final_lost and now - last > req.idle_timeout_s:
                raise CalibrationError(f"{self.name}: the base station went silent for {now - last:.0f} s "
                                       f"after {len(run.readings)} of {run.expected} readings")
        run.wall_s = time.monotonic() - t0
        return run

    def _take(self, run: LocalizeRun, m: object) -> None:
        session = run.request.session
        if isinstance(m, SerialError) and m.request_type == SerialType.START_LOCALIZE:
            name = ErrorCode(m.code).name if m.code in set(int(c) for c in ErrorCode) else str(m.code)
            raise CalibrationError(f"{self.name}: the base station refused to start the self-localization ({name})")
        if isinstance(m, SerialAnchorRange) and m.session == session:
            if m.distance_mm > 0:
                run.readings.append(Reading(m.initiator, m.responder, m.index, m.distance_mm / 1000.0))
            else:
                run.failed += 1
        elif isinstance(m, SerialLocalizeDone) and m.session == session:
            if m.end != LocalizeEnd.TURN:
                run.final = m
            else:
                run.turns[m.anchor] = m


def _reason(e: BaseException) -> str:
    errno = getattr(e, "errno", None)
    if isinstance(errno, int) and errno > 0:
        return os.strerror(errno)
    text = str(e).strip() or type(e).__name__
    return text.splitlines()[0]
