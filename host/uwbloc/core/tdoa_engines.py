"""Python handles on the TDoA engines of the C core (docs/tdoa.md): the anchor that broadcasts
in its slot, the listening tag with its TDoA table and app-channel pages, and the deck's two
modes on one radio (TagNode: the TWR tag or the TDoA listener, as the host selects).

The anchor needs a radio that can transmit at a given time: a `CRadio` (the simulator's C
ops) or a RadioPort with a `tx_start_at(frame, flags, at) -> int` method.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

from uwbloc._core import ffi, lib

from .engines import CRadio, RadioPort, TagSettings, _Bound, _check, attitude_struct, tag_config


@dataclass(frozen=True)
class TdoaAnchorSettings:
    pan_id: int
    address: int
    anchor_id: int
    slot: int
    slot_count: int = 8
    slot_us: int = 500
    distance_gate_mm: int = 0   # 0: the firmware's default
    margin_us: int = 0          # 0: the firmware's default


@dataclass(frozen=True)
class TdoaTagSettings:
    pan_id: int
    clock_gate_ticks: int = 0   # 0: the firmware's default
    max_excess_mm: int = 0


@dataclass(frozen=True)
class TdoaAnchorView:
    """What the tag knows of one anchor."""
    anchor_id: int
    packets: int
    tdoas: int
    skew_ppb: int
    clock_ready: bool


def _counters(c: object, names: tuple[str, ...]) -> dict[str, int]:
    return {k: int(getattr(c, k)) for k in names}


class TdoaAnchorEngine:
    """A TDoA anchor as the anchor firmware runs it."""

    COUNTERS = ("sent", "late", "tx_errors", "heard", "distance_samples", "distance_outliers",
                "slot_conflicts", "id_conflicts", "stamp_changes", "ignored")

    def __init__(self, port: RadioPort | CRadio, settings: TdoaAnchorSettings) -> None:
        # a port without tx_start_at gets the plain table, whose delayed TX is NULL: refused
        delayed = not isinstance(port, CRadio) and hasattr(port, "tx_start_at")
        self._bound = _Bound(port, lib.uwbloc_py_tdoa_radio_ops() if delayed else None)
        self.settings = settings
        cfg = ffi.new("struct tdoa_anchor_config *", {
            "pan_id": settings.pan_id, "address": settings.address, "anchor_id": settings.anchor_id,
            "slot": settings.slot, "slot_count": settings.slot_count, "slot_us": settings.slot_us,
            "distance_gate_mm": settings.distance_gate_mm, "margin_us": settings.margin_us})
        self.ctx = ffi.new("struct tdoa_anchor *")
        _check(lib.tdoa_anchor_init(self.ctx, cfg, self._bound.radio[0]), "tdoa_anchor_init")
        self.on_event = functools.partial(lib.tdoa_anchor_on_event, self.ctx)

    @property
    def counters(self) -> dict[str, int]:
        return _counters(self.ctx.count, self.COUNTERS)

    def distances_mm(self) -> dict[int, int]:
        """The anchor's filtered distances to the others it measured."""
        out = {}
        for i in range(lib.TDOA_ANCHOR_MAX_REMOTES):
            r = self.ctx.remote[i]
            if r.used:
                mm = int(lib.tdoa_anchor_distance_mm(self.ctx, r.id))
                if mm:
                    out[int(r.id)] = mm
        return out


def _tdoa_tag_config(settings: TdoaTagSettings) -> Any:
    return ffi.new("struct tdoa_tag_config *", {
        "pan_id": settings.pan_id, "clock_gate_ticks": settings.clock_gate_ticks,
        "max_excess_mm": settings.max_excess_mm})


class TdoaTagEngine:
    """The Crazyflie's TDoA listener and its table, as the deck firmware runs them."""

    COUNTERS = ("frames", "ignored", "tdoas", "clock_outliers", "restarts", "reordered", "no_reference",
                "implausible")

    def __init__(self, port: RadioPort | CRadio, settings: TdoaTagSettings) -> None:
        self._bound = _Bound(port)
        self.settings = settings
        self.ctx = ffi.new("struct tdoa_tag *")
        _check(lib.tdoa_tag_init(self.ctx, _tdoa_tag_config(settings), self._bound.radio[0]), "tdoa_tag_init")
        self._table = ffi.addressof(self.ctx.table)
        self._reply = ffi.new("uint8_t[]", 64)
        self.on_event = functools.partial(lib.tdoa_tag_on_event, self.ctx)

    def handle_app(self, request: bytes, now_us: int) -> bytes:
        """Answer one app-channel request for the TDoA table, as the deck does."""
        n = lib.tdoa_app_handle(self._table, request, len(request), self._reply, 64, now_us)
        _check(n, "tdoa_app_handle")
        return ffi.buffer(self._reply, n)[:]

    def table_add(self, anchor_a: int, anchor_b: int, tdoa_um: int, now_us: int) -> None:
        """Put one TDoA (distance to b minus distance to a) into the table, as the engine does
        for every measurement. For replaying logged TDoA through the onboard table."""
        _check(lib.tdoa_table_add(self._table, anchor_a, anchor_b, tdoa_um, now_us), "tdoa_table_add")

    @property
    def counters(self) -> dict[str, int]:
        return _counters(self.ctx.count, self.COUNTERS)

    @property
    def table_counters(self) -> dict[str, int]:
        """The TDoA table's: pairs added, evicted before a poll read them, latches."""
        return _counters(self._table.count, ("added", "evicted_unread", "latches"))

    def anchors(self) -> list[TdoaAnchorView]:
        out = []
        for i in range(lib.TDOA_TAG_MAX_ANCHORS):
            a = self.ctx.anchor[i]
            if a.used:
                clock = ffi.addressof(a, "clock")
                out.append(TdoaAnchorView(int(a.id), int(a.packets), int(a.tdoas),
                                          int(lib.tdoa_clock_skew_ppb(clock)), bool(lib.tdoa_clock_ready(clock))))
        return out


class TagNode:
    """The deck firmware's radio side (tag_node.h): the TWR tag and the TDoA listener on one
    radio, in the mode the host's app_config_set selects (TWR at start). `deadline` is the
    engine's next call, as the deck keeps it; handle_app updates it when a request re-plans."""

    def __init__(self, port: RadioPort | CRadio, twr: TagSettings, tdoa: TdoaTagSettings) -> None:
        self._bound = _Bound(port)
        self.ctx = ffi.new("struct tag_node *")
        _check(lib.tag_node_init(self.ctx, tag_config(twr), _tdoa_tag_config(tdoa), self._bound.radio[0]),
               "tag_node_init")
        self._reply = ffi.new("uint8_t[]", 64)
        self._att = ffi.new("struct attitude_sample *")
        self._deadline = ffi.new("uwbloc_time_us *", lib.UWBLOC_NEVER)

    @property
    def mode(self) -> int:
        """A TagMode value."""
        return int(self.ctx.mode)

    @property
    def deadline(self) -> int:
        return int(self._deadline[0])

    def on_event(self, event: int, now_us: int) -> int:
        self._deadline[0] = lib.tag_node_on_event(self.ctx, event, now_us)
        return self.deadline

    def handle_app(self, request: bytes, now_us: int,
                   attitude: tuple[int, int, float, float, float] | None = None) -> bytes:
        """Answer one app-channel request as the deck does (attitude as TagEngine.handle_app's)."""
        n = lib.tag_node_handle(self.ctx, attitude_struct(self._att, attitude), request, len(request),
                                self._reply, 64, now_us, self._deadline)
        _check(n, "tag_node_handle")
        return ffi.buffer(self._reply, n)[:]

    def tdoa_add(self, anchor_a: int, anchor_b: int, tdoa_um: int, now_us: int) -> None:
        """Put one TDoA into the listener's table, as its engine does for each measurement."""
        _check(lib.tdoa_table_add(ffi.addressof(self.ctx.tdoa, "table"), anchor_a, anchor_b, tdoa_um, now_us),
               "tdoa_table_add")
