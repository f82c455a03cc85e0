"""Python handles on the C engines: the simulator's nodes run exactly the firmware's code.

A `RadioPort` is whatever plays the radio (the simulated DW1000 of `uwbloc.sim`, or a test's
fake): the C engines call its methods through the ops table in core_glue.c.
"""
from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from enum import IntEnum
from typing import Any, Protocol

from uwbloc._core import ffi, lib
from uwbloc.protocol import (ADDR_TAG_BASE, PAN_ID, PARAM_ANCHOR_FINAL_TIMEOUT_US, PARAM_BASE_SILENCE_MARGIN_US,
                             PARAM_LOCALIZE_ACK_TIMEOUT_US, PARAM_LOCALIZE_ATTEMPTS_PER_RANGING,
                             PARAM_LOCALIZE_RANGING_GAP_US, PARAM_LOCALIZE_REPLY_TIMEOUT_US,
                             PARAM_LOCALIZE_TOKEN_TRIES, PARAM_TAG_DEFAULT_ANCHORS, PARAM_TAG_RANGING_GAP_US,
                             PARAM_TAG_REPLY_TIMEOUT_US, PARAM_TAG_STALE_US, PARAM_TDMA_DEFAULT_SLOTS, PHASE_UNKNOWN,
                             SLOT_AUTO, anchor_address)

NEVER: int = lib.UWBLOC_NEVER
RX_AFTER: int = lib.RADIO_TX_RX_AFTER


class RadioEvent(IntEnum):
    INIT = lib.RADIO_EVENT_INIT
    TIMEOUT = lib.RADIO_EVENT_TIMEOUT
    PACKET_RECEIVED = lib.RADIO_EVENT_PACKET_RECEIVED
    PACKET_SENT = lib.RADIO_EVENT_PACKET_SENT
    RX_TIMEOUT = lib.RADIO_EVENT_RX_TIMEOUT
    RX_FAILED = lib.RADIO_EVENT_RX_FAILED


class RadioPort(Protocol):
    """The radio ops in Python. Every op can fail as on the firmware's ops table: tx_start,
    rx_start and trx_off return 0 or a negative error, rx_frame and the timestamps None."""

    def tx_start(self, frame: bytes, flags: int) -> int: ...
    def rx_start(self) -> int: ...
    def trx_off(self) -> int: ...
    def rx_frame(self) -> bytes | None: ...
    def tx_timestamp(self) -> int | None: ...
    def rx_timestamp(self) -> int | None: ...


class NullRadio:
    """A radio that hears nothing and whose transmissions go nowhere: a tag engine on it only
    answers the app channel, from a distance table fed by hand (replays, link benchmarks)."""

    def tx_start(self, frame: bytes, flags: int) -> int:
        return 0

    def rx_start(self) -> int:
        return 0

    def trx_off(self) -> int:
        return 0

    def rx_frame(self) -> bytes | None:
        return None

    def tx_timestamp(self) -> int:
        return 0

    def rx_timestamp(self) -> int:
        return 0


# --- the ops table's Python side: `user` is a cffi handle on the RadioPort


@ffi.def_extern()
def py_radio_tx_start(user: Any, frame: Any, length: int, flags: int) -> int:
    return ffi.from_handle(user).tx_start(ffi.buffer(frame, length)[:], flags)


@ffi.def_extern()
def py_radio_tx_start_at(user: Any, frame: Any, length: int, flags: int, at: int) -> int:
    # delayed transmission: only the TDoA anchor's radios have it (tdoa_engines.py)
    return ffi.from_handle(user).tx_start_at(ffi.buffer(frame, length)[:], flags, at)


@ffi.def_extern()
def py_radio_rx_start(user: Any) -> int:
    return ffi.from_handle(user).rx_start()


@ffi.def_extern()
def py_radio_trx_off(user: Any) -> int:
    return ffi.from_handle(user).trx_off()


@ffi.def_extern()
def py_radio_rx_read(user: Any, buf: Any, cap: int) -> int:
    frame = ffi.from_handle(user).rx_frame()
    if frame is None:
        return lib.UWBLOC_ERR_STATE
    if len(frame) > cap:
        return lib.UWBLOC_ERR_NOSPACE
    ffi.memmove(buf, frame, len(frame))
    return len(frame)


def _timestamp(ts: int | None, out: Any) -> int:
    if ts is None:
        return int(lib.UWBLOC_ERR_RADIO)
    out[0] = ts
    return 0


@ffi.def_extern()
def py_radio_tx_timestamp(user: Any, out: Any) -> int:
    return _timestamp(ffi.from_handle(user).tx_timestamp(), out)


@ffi.def_extern()
def py_radio_rx_timestamp(user: Any, out: Any) -> int:
    return _timestamp(ffi.from_handle(user).rx_timestamp(), out)


class CRadio:
    """A radio whose ops are C over a `struct sim_radio` (simradio_glue.c): the engine calling
    it never re-enters Python. The owner fills `state` before an event and collects a pending
    transmission after it (the simulator's medium does)."""

    def __init__(self) -> None:
        self.state = ffi.new("struct sim_radio *")
        self.radio = ffi.new("struct radio *")
        self.radio.ops = lib.sim_radio_ops()
        self.radio.user = self.state


class _Bound:
    """The `struct radio` an engine gets: a CRadio's own, or Python callbacks on a RadioPort
    (kept alive, with its cffi handle, as long as the engine). `ops`: another Python-callback
    table (the TDoA anchor's, with delayed transmission)."""

    def __init__(self, port: RadioPort | CRadio, ops: object = None) -> None:
        self.port = port
        if isinstance(port, CRadio):
            self.radio = port.radio
            return
        self._handle = ffi.new_handle(port)
        self.radio = ffi.new("struct radio *")
        self.radio.ops = lib.uwbloc_py_radio_ops() if ops is None else ops
        self.radio.user = self._handle


class CoreError(RuntimeError):
    """A core function returned a negative error code where the caller's input was valid."""


def _check(code: int, what: str) -> int:
    if code < 0:
        raise CoreError(f"{what} failed with error {code}")
    return code


@dataclass(frozen=True)
class TagSettings:
    """struct tag_config; the defaults are the engine-parameter table's (tag_config_default)."""
    pan_id: int = PAN_ID
    address: int = ADDR_TAG_BASE
    anchor_ids: tuple[int, ...] = tuple(range(PARAM_TAG_DEFAULT_ANCHORS))
    reply_timeout_us: int = PARAM_TAG_REPLY_TIMEOUT_US
    antenna_delay_ticks: int = 0
    ranging_gap_us: int = PARAM_TAG_RANGING_GAP_US
    threshold_mm: int = 0
    rho_permille: int = 1000
    stale_us: int = PARAM_TAG_STALE_US
    slot_count: int = PARAM_TDMA_DEFAULT_SLOTS   # TWR time slots (0: none)
    slot: int = SLOT_AUTO                        # SLOT_AUTO: the address's slot modulo slot_count
    follow_room: bool = True   # no slots given: listen at power-on for a room's and take them (tdma.h)


def tag_config(settings: TagSettings) -> Any:
    """The struct tag_config of `settings`."""
    cfg = ffi.new("struct tag_config *")
    cfg.twr.pan_id = settings.pan_id
    cfg.twr.address = settings.address
    cfg.twr.reply_timeout_us = settings.reply_timeout_us
    cfg.twr.antenna_delay_ticks = settings.antenna_delay_ticks
    cfg.table.threshold_mm = settings.threshold_mm
    cfg.table.rho_permille = settings.rho_permille
    cfg.table.stale_us = settings.stale_us
    cfg.ranging_gap_us = settings.ranging_gap_us
    cfg.slot_count = settings.slot_count
    cfg.slot = settings.slot
    cfg.follow_room = settings.follow_room
    cfg.anchor_count = len(settings.anchor_ids)
    for i, anchor in enumerate(settings.anchor_ids):
        cfg.anchor_ids[i] = anchor
    return cfg


def attitude_struct(buf: Any, attitude: tuple[int, int, float, float, float] | None) -> Any:
    """A struct attitude_sample (in buf) of (seq, t_ms, roll, pitch, yaw), or NULL for None."""
    if attitude is None:
        return ffi.NULL
    buf.seq, buf.t_ms, buf.roll_deg, buf.pitch_deg, buf.yaw_deg = attitude
    return buf


class TdmaState(IntEnum):
    """Where a tag stands with the room's slot schedule (enum tdma_tag_state)."""
    OFF = lib.TDMA_TAG_OFF
    LISTEN = lib.TDMA_TAG_LISTEN
    HEARD = lib.TDMA_TAG_HEARD
    SYNCED = lib.TDMA_TAG_SYNCED


@dataclass(frozen=True)
class SlotStatus:
    slot: int
    slot_count: int
    state: TdmaState
    phase_us: int | None   # where a PING started now would fall in the superframe (None: no schedule)


@dataclass(frozen=True)
class TableEntry:
    anchor_id: int
    value_mm: int
    flags: int
    success_us: int
    rangings: int
    failures: int
    corrections: int


class TagEngine:
    """The Crazyflie's ranging engine and distance table, as the deck firmware runs them."""

    def __init__(self, port: RadioPort | CRadio, settings: TagSettings) -> None:
        self._bound = _Bound(port)
        self.settings = settings
        self.ctx = ffi.new("struct tag_engine *")
        _check(lib.tag_engine_init(self.ctx, tag_config(settings), self._bound.radio[0]), "tag_engine_init")
        self._reply = ffi.new("uint8_t[]", 64)
        self._att = ffi.new("struct attitude_sample *")
        #: on_event(event, now_us) -> next deadline in µs: the C handler itself, bound to this
        #: engine (the simulator calls it for every radio event; no Python frame in between)
        self.on_event = functools.partial(lib.tag_engine_on_event, self.ctx)

    def handle_app(self, request: bytes, now_us: int,
                   attitude: tuple[int, int, float, float, float] | None = None) -> bytes:
        """Answer one app-channel request as the deck does. attitude = (seq, t_ms, roll, pitch, yaw)."""
        n = lib.app_server_handle(self.ctx, attitude_struct(self._att, attitude), request, len(request),
                                  self._reply, 64, now_us)
        _check(n, "app_server_handle")
        return ffi.buffer(self._reply, n)[:]

    def table_update(self, index: int, distance_mm: int, now_us: int) -> None:
        """Put one ranging result into the distance table, as the engine does after an exchange
        (0 = failed). For replaying logged rangings through the onboard table."""
        _check(lib.dist_table_update(ffi.addressof(self.ctx.table), index, distance_mm, now_us), "dist_table_update")

    @property
    def table_settings(self) -> dict[str, int]:
        """The distance table's eq. 5.2 and stale settings, as the engine holds them (one copy)."""
        c = self.ctx.table.cfg
        return {"threshold_mm": int(c.threshold_mm), "rho_permille": int(c.rho_permille), "stale_us": int(c.stale_us)}

    def entries(self) -> list[TableEntry]:
        t = self.ctx.table
        return [TableEntry(e.anchor_id, e.value_mm, e.flags, e.success_us, e.rangings,
                           e.failures, e.corrections) for e in (t.entry[i] for i in range(t.count))]

    def slots(self, now_us: int) -> SlotStatus:
        """The tag's slot, and where it stands with the room's schedule at now_us."""
        t = self.ctx.tdma
        state = TdmaState(int(t.state))
        phase = None
        if state in (TdmaState.HEARD, TdmaState.SYNCED):
            phase = int(lib.tdma_tag_claim(ffi.addressof(self.ctx, "tdma"), now_us).phase_us) \
                if state == TdmaState.SYNCED else None
        return SlotStatus(int(t.slot), int(t.slot_count), state, None if phase == PHASE_UNKNOWN else phase)

    @property
    def listening(self) -> bool:
        """The receiver is on for other tags' exchanges (no schedule yet): the radio hears every frame."""
        return bool(self.ctx.listening)

    @property
    def last_result(self) -> tuple[int, int, int]:
        """(anchor id, distance_mm, result code) of the latest completed ranging (0 mm: failed)."""
        last = self.ctx.last
        return int(last.anchor_id), int(last.distance_mm), int(last.result)


@dataclass(frozen=True)
class LocalizeSettings:
    """Self-localization timing (struct localize_config); the defaults are the engine-parameter
    table's (localize_config_default)."""
    reply_timeout_us: int = PARAM_LOCALIZE_REPLY_TIMEOUT_US
    antenna_delay_ticks: int = 0      # as TagSettings: what the initiator subtracts in software
    ranging_gap_us: int = PARAM_LOCALIZE_RANGING_GAP_US
    ack_timeout_us: int = PARAM_LOCALIZE_ACK_TIMEOUT_US
    token_tries: int = PARAM_LOCALIZE_TOKEN_TRIES
    attempts_per_ranging: int = PARAM_LOCALIZE_ATTEMPTS_PER_RANGING


def _localize_config(c: object, pan_id: int, address: int, s: LocalizeSettings) -> None:
    c.twr.pan_id = pan_id  # type: ignore[attr-defined]
    c.twr.address = address  # type: ignore[attr-defined]
    c.twr.reply_timeout_us = s.reply_timeout_us  # type: ignore[attr-defined]
    c.twr.antenna_delay_ticks = s.antenna_delay_ticks  # type: ignore[attr-defined]
    t = c.timing  # type: ignore[attr-defined]
    t.ranging_gap_us = s.ranging_gap_us
    t.ack_timeout_us = s.ack_timeout_us
    t.token_tries = s.token_tries
    t.attempts_per_ranging = s.attempts_per_ranging


def _localize_counters(le: object) -> dict[str, int]:
    c = le.count  # type: ignore[attr-defined]
    return {k: int(getattr(c, k)) for k in
            ("rangings", "failures", "reports", "tokens_taken", "tokens_sent", "duplicates", "ignored",
             "radio_errors")}


@dataclass(frozen=True)
class AnchorSettings:
    """struct anchor_config for anchor `anchor_id` (0-255; it answers at anchor_address(id));
    the defaults are the engine-parameter table's (anchor_config_default)."""
    pan_id: int = PAN_ID
    anchor_id: int = 0
    final_timeout_us: int = PARAM_ANCHOR_FINAL_TIMEOUT_US
    localize: LocalizeSettings = LocalizeSettings()


class AnchorEngine:
    """An anchor's responder, as the anchor firmware runs it."""

    def __init__(self, port: RadioPort | CRadio, settings: AnchorSettings) -> None:
        self._bound = _Bound(port)
        self.settings = settings
        cfg = ffi.new("struct anchor_config *")
        cfg.final_timeout_us = settings.final_timeout_us
        _localize_config(cfg.localize, settings.pan_id, anchor_address(settings.anchor_id), settings.localize)
        self.ctx = ffi.new("struct anchor_engine *")
        _check(lib.anchor_engine_init(self.ctx, cfg, self._bound.radio[0]), "anchor_engine_init")
        self.on_event = functools.partial(lib.anchor_engine_on_event, self.ctx)

    @property
    def counters(self) -> dict[str, int]:
        c = self.ctx.count
        return {"pings": c.pings, "reports": c.reports, "timeouts": c.timeouts, "ignored": c.ignored,
                "radio_errors": c.radio_errors, "out_of_slot": c.out_of_slot}

    @property
    def localize_counters(self) -> dict[str, int]:
        """The self-localization engine's counters (turns, rangings, tokens)."""
        return _localize_counters(self.ctx.localize)

    @property
    def localizing(self) -> bool:
        """The anchor holds or is passing the self-localization token."""
        return bool(lib.localize_engine_active(ffi.addressof(self.ctx.localize)))


@ffi.def_extern()
def py_base_sink_send(user: Any, msg: Any, length: int) -> int:
    return ffi.from_handle(user)(ffi.buffer(msg, length)[:])


class BaseBridge:
    """The base station's core (base_bridge.c): the token sequence and the forwarding of the
    anchors' reports. `sink(message)` receives every serial message it sends ([type][fields],
    unframed; the platform frames it) and returns 0 or a negative error."""

    def __init__(self, port: RadioPort | CRadio, settings: LocalizeSettings, sink: Callable[[bytes], int],
                 pan_id: int, address: int, silence_margin_us: int = PARAM_BASE_SILENCE_MARGIN_US) -> None:
        self._bound = _Bound(port)
        self._sink = sink
        self._sink_handle = ffi.new_handle(sink)
        cfg = ffi.new("struct base_bridge_config *")
        _localize_config(cfg.token, pan_id, address, settings)
        cfg.silence_margin_us = silence_margin_us
        self.ctx = ffi.new("struct base_bridge *")
        _check(lib.uwbloc_py_base_bridge_init(self.ctx, cfg, self._bound.radio[0], self._sink_handle),
               "base_bridge_init")
        self._start = ffi.new("struct proto_serial_start_localize *")
        self.on_event = functools.partial(lib.base_bridge_on_event, self.ctx)

    def start(self, message: bytes, now_us: int) -> int:
        """A serial_start_localize message from the host: 0, or the negative error the platform
        answers with serial_error (decode errors included, as the firmware's main loop does)."""
        err = int(lib.proto_serial_start_localize_decode(self._start, message, len(message)))
        if err < 0:
            return err
        return int(lib.base_bridge_start(self.ctx, self._start, now_us))

    @property
    def state(self) -> int:
        """PROTO_BASE_STATE_*: what the platform reports in serial_status."""
        return int(self.ctx.state)

    @property
    def deadline(self) -> int:
        return int(lib.base_bridge_deadline(self.ctx))

    @property
    def counters(self) -> dict[str, int]:
        c = self.ctx.count
        return {k: int(getattr(c, k)) for k in ("uwb_rx", "forwarded", "ignored", "sink_errors", "sessions", "gave_up",
                                                "radio_errors")}
