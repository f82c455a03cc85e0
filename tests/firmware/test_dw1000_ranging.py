"""A full DS-TWR exchange on the firmware's real code path: the core's tag and anchor engines,
each on its own DW1000 driver instance, each driver on its own register model, the two models
joined by the model's air. Nothing is Python but the chips and the propagation."""
from __future__ import annotations


import pytest

from .board_loop import run_boards, ticks
from .dw1000_model import C_AIR, TICK_HZ

from uwbloc.protocol import anchor_address, tag_address

PAN, TAG_ADDR = 0xDECA, tag_address(0)
IRQ_LATENCY_US = 40  # IRQ pin to handler on the MCU, plus its SPI reads: gives realistic replies


class Node:
    def __init__(self, core, bus, kind: str, **cfg) -> None:  # type: ignore[no-untyped-def]
        ffi, lib = core
        self.ffi, self.lib, self.bus, self.kind = ffi, lib, bus, kind
        self.deadline = lib.UWBLOC_NEVER
        self.irq_due: int | None = None
        self.events: list[int] = []
        if kind == "tag":
            c = ffi.new("struct tag_config *")
            c.twr.pan_id, c.twr.address = PAN, TAG_ADDR
            c.twr.reply_timeout_us = cfg.get("reply_timeout_us", 2000)
            c.twr.antenna_delay_ticks = cfg.get("antenna_delay_ticks", 0)
            c.table.threshold_mm, c.table.rho_permille, c.table.stale_us = 0, 1000, 1_000_000
            c.ranging_gap_us = cfg.get("gap_us", 1000)
            ids = cfg["anchors"]
            c.anchor_count = len(ids)
            for i, a in enumerate(ids):
                c.anchor_ids[i] = a
            self.ctx = ffi.new("struct tag_engine *")
            assert lib.tag_engine_init(self.ctx, c, bus.radio()) == 0
            self._on = lib.tag_engine_on_event
        else:
            c = ffi.new("struct anchor_config *")
            lib.anchor_config_default(c, cfg["anchor_id"])
            c.final_timeout_us = 3000
            self.ctx = ffi.new("struct anchor_engine *")
            assert lib.anchor_engine_init(self.ctx, c, bus.radio()) == 0
            self._on = lib.anchor_engine_on_event

    def deliver(self, ev: int, now_us: int) -> None:
        self.events.append(ev)
        self.deadline = self._on(self.ctx, ev, now_us)


def run(nodes: list[Node], duration_us: float) -> None:
    """The platforms' event loops, interleaved in simulated time."""
    air = nodes[0].bus.model.air
    lib = nodes[0].lib
    for n in nodes:
        n.deliver(lib.RADIO_EVENT_INIT, air.now_us())
    run_boards(air, nodes, air.now + ticks(duration_us), irq_latency_us=IRQ_LATENCY_US,
               timeout_event=lib.RADIO_EVENT_TIMEOUT)


@pytest.fixture
def engines_present(core):  # type: ignore[no-untyped-def]
    _, lib = core
    if not hasattr(lib, "tag_engine_init"):
        pytest.fail("the core's engines are missing from uwbloc._core")


def _setup(radios, core, distance_m, *, anchor_cfg=None, tag_kw=None, **tag_cfg):  # type: ignore[no-untyped-def]
    tag_bus = radios("tag", position=(0.0, 0.0, 0.0), drift_ppm=+12.0, clock_offset=987_654_321)
    anc_bus = radios("anchor1", position=(distance_m, 0.0, 0.0), drift_ppm=-9.0,
                     clock_offset=(1 << 40) - 5_000_000)  # wraps during the run
    assert tag_bus.init(tag_bus.config(short_addr=TAG_ADDR, **(tag_kw or {}))) == 0
    assert anc_bus.init(anc_bus.config(short_addr=anchor_address(1), **(anchor_cfg or {}))) == 0
    tag = Node(core, tag_bus, "tag", anchors=[1], **tag_cfg)
    anchor = Node(core, anc_bus, "anchor", anchor_id=1)
    return tag, anchor


@pytest.mark.parametrize("distance_m", [0.5, 3.0, 11.25])
def test_ds_twr_over_two_dw1000_models(radios, core, engines_present, distance_m) -> None:  # type: ignore[no-untyped-def]
    tag, anchor = _setup(radios, core, distance_m)
    run([tag, anchor], 20_000)
    entry = tag.ctx.table.entry[0]
    assert entry.rangings >= 5 and entry.failures == 0
    assert anchor.ctx.count.reports >= 5
    # ticks are 4.7 mm; clock drift of +-10 ppm is cancelled by the asymmetric formula
    assert abs(entry.value_mm - distance_m * 1000) <= 10, entry.value_mm
    ev = tag.lib
    assert ev.RADIO_EVENT_PACKET_SENT in tag.events and ev.RADIO_EVENT_PACKET_RECEIVED in tag.events


def test_antenna_delay_in_software_instead_of_the_radio(radios, core, engines_present) -> None:  # type: ignore[no-untyped-def]
    """Radios with TX_ANTD = LDE_RXANTD = 0: the engine must subtract the one-way delay
    (16436 + 16436 ticks) itself, as Bitcraze's Loco deck does."""
    zero = {"tx_antenna_delay": 0, "rx_antenna_delay": 0}
    tag, anchor = _setup(radios, core, 4.0, anchor_cfg=zero, tag_kw=zero,
                         antenna_delay_ticks=2 * 16436)
    run([tag, anchor], 10_000)
    entry = tag.ctx.table.entry[0]
    assert entry.rangings >= 3 and abs(entry.value_mm - 4000) <= 10


def test_uncompensated_antenna_delay_is_visible(radios, core, engines_present) -> None:  # type: ignore[no-untyped-def]
    """Neither radio nor engine compensating: the exchange measures 4 m plus the physical
    antenna delays, c * (16436 + 16436) ticks = 154 m."""
    zero = {"tx_antenna_delay": 0, "rx_antenna_delay": 0}
    tag, anchor = _setup(radios, core, 4.0, anchor_cfg=zero, tag_kw=zero)
    run([tag, anchor], 10_000)
    entry = tag.ctx.table.entry[0]
    bias_mm = 2 * 16436 / TICK_HZ * C_AIR * 1000
    assert entry.rangings >= 3
    assert abs(entry.value_mm - (4000 + bias_mm)) <= 10, entry.value_mm


def test_anchor_on_another_channel_is_not_heard(radios, core, engines_present) -> None:  # type: ignore[no-untyped-def]
    tag, anchor = _setup(radios, core, 2.0, anchor_cfg={"channel": 5})
    run([tag, anchor], 10_000)
    entry = tag.ctx.table.entry[0]
    assert entry.rangings >= 2 and entry.failures == entry.rangings and entry.value_mm == 0
    assert anchor.ctx.count.pings == 0


def test_missed_final_the_anchor_listens_again_with_the_receiver_off_first(radios, core,  # type: ignore[no-untyped-def]
                                                                        engines_present) -> None:
    """The tag's FINALs are lost for a while: the anchor's receiver, left on after its ANSWER
    (WAIT4RESP), must be switched off before it listens again (the register model refuses an
    RXENAB on a running receiver), and the anchor answers the next exchanges."""
    tag, anchor = _setup(radios, core, 3.0)
    air = tag.bus.model.air
    air.drop = lambda sender, psdu: sender == "tag" and len(psdu) == 12 and psdu[9] == 3  # FINAL
    run([tag, anchor], 15_000)
    assert anchor.ctx.count.timeouts >= 2 and anchor.ctx.count.reports == 0
    air.drop = lambda sender, psdu: False
    run([tag, anchor], 15_000)
    entry = tag.ctx.table.entry[0]
    assert anchor.ctx.count.reports >= 3 and abs(entry.value_mm - 3000) <= 10
