"""The anchor image's TDoA role, run on the host: tdoa_station.c from firmware/anchor/src (the
build's cycle and the slot from the anchor id) with the core's TDoA anchor on the real DW1000
driver, one register model per anchor, and a Crazyflie's deck code (the core's tag_node on the
same driver) switched to TDoA by its host over the app channel. The SPI transactions take their
time at the boards' SPI clocks (the anchor's 10.5 MHz, the deck's 11.5 MHz), so the measured
lead of every delayed transmission is what a board's polled SPI leaves of its slot."""
from __future__ import annotations

import importlib.util
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from uwbloc.core.engines import TagSettings, tag_config
from uwbloc.protocol import (PROTO_VERSION, TDOA_PER_PAGE, AppConfig, AppConfigSet, AppPoll, AppTdoa, PollKind,
                             TagMode, anchor_address, decode_app, tag_address)

from .board_loop import run_boards, ticks
from .dw1000_harness import PRELUDE, Bus
from .dw1000_model import TICK_HZ, TS_MASK, Air, Dw1000Model

ROOT = Path(__file__).resolve().parents[2]
ANCHOR_SRC = ROOT / "firmware" / "anchor" / "src"
COMMON = ROOT / "firmware" / "common"
CORE_CDEF = ROOT / "host" / "uwbloc" / "core"

SLOTS, SLOT_US = 4, 1000
ANCHOR_SPI_HZ = 84_000_000 // 8   # spi.c: APB2 / 8, the fastest at or below the DW1000's 20 MHz
DECK_SPI_HZ = 11_500_000          # the deck's SPI_BAUDRATE_12MHZ
IRQ_LATENCY_US = 10               # EXTI to the main loop's service of the DW1000
SHR_US = 136 * 1017.63e-3         # preamble 128 + SFD 8 symbols at 64 MHz PRF
PAN = 0xDECA
ROOM = ((0.0, 0.0, 0.2), (6.0, 0.0, 2.8), (6.0, 6.0, 0.2), (0.0, 6.0, 2.8))
TAG_AT = (2.0, 3.5, 1.0)

CDEF = """
struct tdoa_anchor_config { uint16_t pan_id; uint16_t address; uint8_t anchor_id; uint8_t slot; uint8_t slot_count;
    uint16_t slot_us; uint16_t distance_gate_mm; uint16_t margin_us; };
struct tdoa_anchor_counters { uint32_t sent; uint32_t late; uint32_t tx_errors; uint32_t heard;
    uint32_t distance_samples; uint32_t distance_outliers; uint32_t slot_conflicts; uint32_t id_conflicts;
    uint32_t stamp_changes; uint32_t ignored; uint32_t radio_errors; };
struct tdoa_anchor { struct tdoa_anchor_config cfg; struct tdoa_anchor_counters count; ...; };
void tdoa_station_config(struct tdoa_anchor_config *cfg, uint8_t id);
int tdoa_station_init(struct tdoa_anchor *a, struct dw1000_dev *dw, uint8_t id);
uint64_t tdoa_anchor_on_event(struct tdoa_anchor *a, enum radio_event ev, uint64_t now);
uint16_t tdoa_anchor_distance_mm(const struct tdoa_anchor *a, uint8_t id);
"""


@pytest.fixture(scope="module")
def station(tmp_path_factory):  # type: ignore[no-untyped-def]
    """tdoa_station.c built as the Makefile builds it for `make ROLE=tdoa SLOTS=4 SLOT_US=1000`."""
    cffi = pytest.importorskip("cffi")
    tmp = tmp_path_factory.mktemp("tdoa_station")
    ffi = cffi.FFI()
    ffi.cdef(PRELUDE + (CORE_CDEF / "dw1000_cdef.h").read_text() + CDEF)
    sources = [ANCHOR_SRC / "tdoa_station.c"] + [COMMON / "src" / f"{n}.c" for n in
                                                  ("dw1000", "tdoa_anchor", "tdoa_clock", "twr")]
    ffi.set_source("_anchor_tdoa_station", '#include "tdoa_station.h"\n' + (CORE_CDEF / "dw1000_glue.c").read_text(),
                   sources=[str(s) for s in sources], include_dirs=[str(ANCHOR_SRC), str(COMMON / "include")],
                   define_macros=[("UWBLOC_TDOA_SLOTS", str(SLOTS)), ("UWBLOC_TDOA_SLOT_US", str(SLOT_US))],
                   extra_compile_args=["-std=c11", "-O1", "-Wall", "-Wextra", "-Werror", "-Wconversion", "-Wshadow"])
    so = ffi.compile(tmpdir=str(tmp), verbose=False)
    spec = importlib.util.spec_from_file_location("_anchor_tdoa_station", so)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["_anchor_tdoa_station"] = mod
    spec.loader.exec_module(mod)
    return mod.ffi, mod.lib


class TimedBus(Bus):
    """A board's SPI bus with time; it notes the lead each delayed transmission was commanded
    with (DX_TIME against the chip's clock when SYS_CTRL TXSTRT|TXDLYS is written)."""

    def __init__(self, ffi, lib, model: Dw1000Model, spi_hz: int) -> None:  # type: ignore[no-untyped-def]
        super().__init__(ffi, lib, model)
        self.fast_hz, self.spi_timing, self.transaction_overhead_us = spi_hz, True, 2.0
        self.leads_us: list[float] = []
        self.commanded_busy: list[float] = []  # spi_busy_us at each TXSTRT|TXDLYS

    def write(self, header: bytes, payload: bytes) -> int:
        if header[0] & 0x3F == 0x0D and payload and payload[0] & 0x06 == 0x06:
            m = self.model
            lead = (m.get(0x0A, 0, 5) & ~0x1FF) - m.device_time()
            self.leads_us.append((lead & TS_MASK) * 1e6 / TICK_HZ)
            self.commanded_busy.append(self.spi_busy_us)
        return super().write(header, payload)


@dataclass
class Node:
    bus: TimedBus
    on_event: object  # (event, now_us) -> deadline
    deadline: int = 2**64 - 1
    irq_due: int | None = None
    serviced_busy: list[float] = field(default_factory=list)  # bus.spi_busy_us as each IRQ's service starts

    def deliver(self, event: int, now_us: int) -> None:
        self.deadline = self.on_event(event, now_us)  # type: ignore[operator]


def run(air: Air, nodes: list[Node], until_us: float,
        every: tuple[float, Callable[[], None]] | None = None) -> None:
    """The boards' event loops on the air's clock, `every` = (period_us, fn) a host poll between events."""
    run_boards(air, nodes, ticks(until_us), irq_latency_us=IRQ_LATENCY_US, timeout_event=1,  # RADIO_EVENT_TIMEOUT
               every=every, on_irq=lambda n: n.serviced_busy.append(n.bus.spi_busy_us))  # type: ignore[attr-defined]


def _room(station, core):  # type: ignore[no-untyped-def]
    sffi, slib = station
    cffi_, clib = core
    air = Air()
    anchors = []
    for i, pos in enumerate(ROOM):
        bus = TimedBus(sffi, slib, Dw1000Model(f"anchor {i}", air, position=pos, drift_ppm=(-1) ** i * 20.0 - i,
                                                clock_offset=(1 << 40) - 30_000_000 * (i + 1)), ANCHOR_SPI_HZ)
        assert bus.init(bus.config(short_addr=anchor_address(i))) == 0
        ctx = sffi.new("struct tdoa_anchor *")
        assert slib.tdoa_station_init(ctx, bus.dev, i) == 0  # slot = the anchor id
        anchors.append((Node(bus, lambda ev, now, c=ctx: slib.tdoa_anchor_on_event(c, ev, now)), ctx))
    deck_bus = TimedBus(cffi_, clib, Dw1000Model("deck", air, position=TAG_AT, drift_ppm=7.0,
                                                 clock_offset=555_000_000_000), DECK_SPI_HZ)
    assert deck_bus.init(deck_bus.config(short_addr=tag_address(1))) == 0
    node = cffi_.new("struct tag_node *")
    tdoa_cfg = cffi_.new("struct tdoa_tag_config *", {"pan_id": PAN})
    settings = TagSettings(pan_id=PAN, address=tag_address(1), anchor_ids=(0, 1, 2, 3))
    assert clib.tag_node_init(node, tag_config(settings), tdoa_cfg, deck_bus.radio()) == 0
    deck = Node(deck_bus, lambda ev, now: clib.tag_node_on_event(node, ev, now))
    return air, anchors, deck, node


def _handle(core, node, request: bytes, now_us: int, deck: Node):  # type: ignore[no-untyped-def]
    ffi, lib = core
    reply, deadline = ffi.new("uint8_t[]", 64), ffi.new("uint64_t *", deck.deadline)
    n = lib.tag_node_handle(node, ffi.NULL, request, len(request), reply, 64, now_us, deadline)
    assert n > 0
    deck.deadline = int(deadline[0])
    return decode_app(ffi.buffer(reply, n)[:])


def test_tdoa_role_broadcasts_in_its_slot_and_a_deck_switched_to_tdoa_measures(station, core) -> None:  # type: ignore[no-untyped-def]
    air, anchors, deck, node = _room(station, core)
    nodes = [n for n, _ in anchors] + [deck]
    for n in nodes:
        n.deadline = n.on_event(0, air.now_us())  # RADIO_EVENT_INIT
    request = AppConfigSet(anchor_count=4, anchor_ids=(0, 1, 2, 3) + (0,) * 12, rho_permille=1000,
                           proto_version=PROTO_VERSION, mode=TagMode.TDOA).encode()
    cfg = _handle(core, node, request, air.now_us(), deck)
    assert isinstance(cfg, AppConfig) and cfg.mode == TagMode.TDOA

    samples: list[tuple[int, int, float, int]] = []

    def poll() -> None:
        first = _handle(core, node, AppPoll(what=PollKind.TDOA, page=0).encode(), air.now_us(), deck)
        assert isinstance(first, AppTdoa)
        pages = [first] + [_handle(core, node, AppPoll(what=PollKind.TDOA, page=p).encode(), air.now_us(), deck)
                           for p in range(1, math.ceil(first.fresh_total / TDOA_PER_PAGE))]
        if air.now_us() > 100_000:  # the anchors and the deck's clock estimates have settled
            samples.extend((e.anchor_a, e.anchor_b, e.tdoa_mm / 1000, e.count)
                           for p in pages for e in p.entries[:first.fresh_total - TDOA_PER_PAGE * p.page])

    run(air, nodes, 400_000, every=(15_000, poll))

    errors = []
    for a, b, tdoa_m, _count in samples:
        truth = math.dist(TAG_AT, ROOM[b]) - math.dist(TAG_AT, ROOM[a])
        errors.append(tdoa_m - truth)
    counts = [ctx.count for _, ctx in anchors]
    leads = [x for n, _ in anchors for x in n.bus.leads_us]
    # From the predecessor's frame (its RXFCG interrupt) to the command of our delayed TX: the
    # receive-to-load path a slot must leave room for, with the SPI at the board's clock. Counted
    # on the anchor's own bus (the loop runs the boards one after another, so its clock would
    # also count the others' work done meanwhile).
    paths = [IRQ_LATENCY_US + b - max(s for s in n.serviced_busy if s <= b)
             for n, _ in anchors for b in n.bus.commanded_busy[5:]]
    print(f"\nTDoA role, {SLOTS} slots of {SLOT_US} us, 0.4 s: sent {[c.sent for c in counts]}, late "
          f"{[c.late for c in counts]}; delayed TX commanded {min(leads):.0f}-{max(leads):.0f} us ahead of its RMARKER "
          f"(preamble {SHR_US:.1f} us, driver minimum 155 us); frame received to TX commanded "
          f"{min(paths):.0f}-{max(paths):.0f} us (IRQ latency {IRQ_LATENCY_US} us, SPI at {ANCHOR_SPI_HZ / 1e6} MHz, "
          f"CPU time not modelled); deck: {len(samples)} pair means, worst {max(map(abs, errors)) * 1000:.1f} mm")
    for c in counts:
        assert c.late == 0 and c.tx_errors == 0 and c.slot_conflicts == 0 and c.radio_errors == 0
        assert c.sent >= 0.4 / (SLOTS * SLOT_US * 1e-6) - 25  # every cycle once the room has formed
    assert min(leads) > 155
    assert {(a, b) for a, b, _, _ in samples} >= {(0, 1), (1, 2), (2, 3), (0, 3)}  # the ring's pairs
    assert len(samples) > 60 and max(map(abs, errors)) < 0.01
    for n in nodes:
        assert n.bus.model.errors == []
    # the anchors measured each other from the broadcasts (DS-TWR), as the deck's pairs need
    for i, (_, ctx) in enumerate(anchors):
        j = (i + 1) % SLOTS
        mm = station[1].tdoa_anchor_distance_mm(ctx, j)
        assert abs(mm - 1000 * math.dist(ROOM[i], ROOM[j])) < 15, (i, j, mm)


def test_the_slot_is_the_anchor_id_and_one_outside_the_cycle_does_not_start(station) -> None:  # type: ignore[no-untyped-def]
    ffi, lib = station
    cfg = ffi.new("struct tdoa_anchor_config *")
    lib.tdoa_station_config(cfg, 3)
    assert (cfg.anchor_id, cfg.slot, cfg.slot_count, cfg.slot_us, cfg.address, cfg.pan_id) == (
        3, 3, SLOTS, SLOT_US, anchor_address(3), PAN)
    bus = Bus(ffi, lib, Dw1000Model("anchor", Air()))
    assert bus.init() == 0
    ctx = ffi.new("struct tdoa_anchor *")
    assert lib.tdoa_station_init(ctx, bus.dev, SLOTS) == lib.UWBLOC_ERR_RANGE  # main.c: FAULT, retried
