"""The anchor firmware's serial link and base-station role, run on the host: host_link.c and
base_station.c from firmware/anchor/src (the core's base bridge on the board's radio and link)
over a fake USART (anchor_host/fake_usart.c), the real DW1000 driver over the register model,
and the host's own framing (uwbloc.protocol) on the other end of the wire."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

from .dw1000_harness import PRELUDE, Bus
from .dw1000_model import Air, Dw1000Model

ROOT = Path(__file__).resolve().parents[2]
ANCHOR_SRC = ROOT / "firmware" / "anchor" / "src"
COMMON = ROOT / "firmware" / "common"
CORE_CDEF = ROOT / "host" / "uwbloc" / "core"

CDEF = """
struct serial_frame_stats { uint32_t frames; uint32_t garbage; uint32_t crc; uint32_t truncated;
    uint32_t oversized; uint32_t unknown_type; };
struct serial_frame_rx { struct serial_frame_stats stats; ...; };
struct host_link { struct serial_frame_rx rx; uint32_t tx_frames; uint32_t tx_dropped; };
struct base_bridge_counters { uint32_t uwb_rx; uint32_t forwarded; uint32_t ignored; uint32_t sink_errors;
    uint32_t sessions; uint32_t gave_up; uint32_t radio_errors; };
struct base_bridge { uint8_t state; uint8_t session; struct base_bridge_counters count; ...; };
struct base_station { struct base_bridge bridge; ...; };
struct proto_serial_start_localize { uint8_t session; uint8_t rangings; uint8_t anchor_count;
    uint8_t anchor_ids[16]; uint16_t pair_timeout_ms; };
void host_link_init(struct host_link *link);
int host_link_poll(struct host_link *link, uint8_t *msg, size_t cap);
int host_link_send(struct host_link *link, const uint8_t *msg, size_t len);
int host_link_send_error(struct host_link *link, int code, uint8_t request_type);
uint32_t host_link_errors(const struct host_link *link);
int base_station_init(struct base_station *b, struct dw1000_dev *dw, struct host_link *link, uint64_t now);
int base_bridge_start(struct base_bridge *b, const struct proto_serial_start_localize *req, uint64_t now);
uint64_t base_bridge_on_event(struct base_bridge *b, enum radio_event ev, uint64_t now);
void fake_usart_feed(const uint8_t *data, size_t len);
size_t fake_usart_take(uint8_t *out, size_t cap);
void fake_usart_limit_tx(size_t cap);
"""


@pytest.fixture(scope="module")
def anchor_host(tmp_path_factory):  # type: ignore[no-untyped-def]
    cffi = pytest.importorskip("cffi")
    tmp = tmp_path_factory.mktemp("anchor_host")
    ffi = cffi.FFI()
    ffi.cdef(PRELUDE + (CORE_CDEF / "dw1000_cdef.h").read_text() + CDEF)
    sources = [ANCHOR_SRC / "host_link.c", ANCHOR_SRC / "base_station.c",
               Path(__file__).parent / "anchor_host" / "fake_usart.c"]
    sources += [COMMON / "src" / f"{n}.c" for n in ("dw1000", "serial_frame", "cobs", "crc16", "base_bridge",
                                                    "localize_engine", "twr_initiator", "twr")]
    ffi.set_source("_anchor_host_link",
                   '#include "host_link.h"\n#include "base_station.h"\n'
                   "void fake_usart_feed(const uint8_t *, size_t);\n"
                   "size_t fake_usart_take(uint8_t *, size_t);\n"
                   "void fake_usart_limit_tx(size_t);\n" + (CORE_CDEF / "dw1000_glue.c").read_text(),
                   sources=[str(s) for s in sources],
                   include_dirs=[str(ANCHOR_SRC), str(COMMON / "include")],
                   extra_compile_args=["-std=c11", "-O1", "-Wall", "-Wextra", "-Wconversion",
                                       "-Wshadow"])
    so = ffi.compile(tmpdir=str(tmp), verbose=False)
    spec = importlib.util.spec_from_file_location("_anchor_host_link", so)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["_anchor_host_link"] = mod
    spec.loader.exec_module(mod)
    return mod.ffi, mod.lib


def _wire(ffi, lib) -> bytes:  # type: ignore[no-untyped-def]
    buf = ffi.new("uint8_t[]", 4096)
    return bytes(ffi.buffer(buf, lib.fake_usart_take(buf, 4096)))


def test_status_request_frame_is_received_and_errors_go_back(anchor_host) -> None:  # type: ignore[no-untyped-def]
    from uwbloc.protocol.framing import FrameReader, encode_frame
    from uwbloc.protocol.generated import SerialError, SerialStatusRequest

    ffi, lib = anchor_host
    link = ffi.new("struct host_link *")
    lib.host_link_init(link)
    msg = ffi.new("uint8_t[]", 64)
    wire = b"\x13\x37\x00" + encode_frame(SerialStatusRequest()) + encode_frame(SerialStatusRequest())[:-3]
    lib.fake_usart_feed(wire, len(wire))
    n = lib.host_link_poll(link, msg, 64)
    assert bytes(ffi.buffer(msg, n)) == SerialStatusRequest().encode()
    assert lib.host_link_poll(link, msg, 64) == 0  # the second frame is not complete yet
    assert lib.host_link_errors(link) == 1          # the garbage before the first one
    assert lib.host_link_send_error(link, lib.UWBLOC_ERR_STATE, 0x01) == 0
    out = FrameReader().feed(_wire(ffi, lib))
    assert out == [SerialError(code=lib.UWBLOC_ERR_STATE, request_type=0x01)]


def test_full_uart_ring_drops_the_frame_whole(anchor_host) -> None:  # type: ignore[no-untyped-def]
    ffi, lib = anchor_host
    link = ffi.new("struct host_link *")
    lib.host_link_init(link)
    lib.fake_usart_limit_tx(5)
    try:
        assert lib.host_link_send_error(link, -1, 2) == lib.UWBLOC_ERR_NOSPACE
        assert _wire(ffi, lib) == b"" and link.tx_dropped == 1
    finally:
        lib.fake_usart_limit_tx(4096)


def test_base_station_starts_a_sequence_and_forwards_its_reports(anchor_host) -> None:  # type: ignore[no-untyped-def]
    from uwbloc.protocol.framing import FrameReader
    from uwbloc.protocol import ADDR_BASE_STATION, anchor_address
    from uwbloc.protocol.generated import MacHeader, SerialAnchorRange, UwbAnchorRange, UwbLocalize, decode_uwb

    ffi, lib = anchor_host
    air = Air()
    base_bus, anchor0 = Bus(ffi, lib, Dw1000Model("base", air)), Bus(ffi, lib, Dw1000Model("anchor 0", air))
    assert base_bus.init(base_bus.config(short_addr=ADDR_BASE_STATION)) == 0
    assert anchor0.init(anchor0.config(short_addr=anchor_address(0))) == 0
    link = ffi.new("struct host_link *")
    lib.host_link_init(link)
    base = ffi.new("struct base_station *")
    assert lib.base_station_init(base, base_bus.dev, link, 0) == 0

    req = ffi.new("struct proto_serial_start_localize *")
    req.session, req.rangings, req.anchor_count, req.pair_timeout_ms = 9, 3, 6, 50
    for i in range(6):
        req.anchor_ids[i] = i  # anchors 0-5, as the Crazyflie numbers them
    assert lib.dw1000_rx_enable(anchor0.dev, 0) == 0
    assert lib.base_bridge_start(ffi.addressof(base, "bridge"), req, 1000) == 0
    assert base.bridge.state == 1  # LOCALIZING
    air.advance_us(1000)
    for ev in base_bus.irq():
        lib.base_bridge_on_event(ffi.addressof(base, "bridge"), ev, 2000)
    assert anchor0.irq() == [lib.RADIO_EVENT_PACKET_RECEIVED]
    token = decode_uwb(anchor0.rx_frame())  # the token went to the lowest id, anchor 0 (seed 4.3.2)
    assert isinstance(token, UwbLocalize) and (token.session, token.rangings, token.anchor_count) == (9, 3, 6)
    assert token.anchor_ids[:6] == (0, 1, 2, 3, 4, 5)
    assert token.hdr.dst == anchor_address(0) and token.base_addr == ADDR_BASE_STATION

    a3 = anchor_address(3)
    for frame in (UwbAnchorRange(hdr=MacHeader(seq=7, pan_id=0xDECA, dst=ADDR_BASE_STATION, src=a3), session=9,
                                 initiator=3, responder=5, index=2, distance_mm=4321).encode(),
                  UwbAnchorRange(hdr=MacHeader(seq=8, pan_id=0xDECA, dst=ADDR_BASE_STATION, src=a3), session=4,
                                 initiator=3, responder=5).encode()):  # another session's
        base_bus.model.inject(frame, after_us=10)
        air.advance_us(1000)
        for ev in base_bus.irq():
            lib.base_bridge_on_event(ffi.addressof(base, "bridge"), ev, 3000)
    out = FrameReader().feed(_wire(ffi, lib))
    assert SerialAnchorRange(session=9, initiator=3, responder=5, index=2, distance_mm=4321) in out
    assert not any(isinstance(m, SerialAnchorRange) and m.session == 4 for m in out)
    assert lib.base_bridge_start(ffi.addressof(base, "bridge"), req, 4000) == lib.UWBLOC_ERR_STATE  # one at a time
    assert base_bus.model.errors == [] and anchor0.model.errors == []
