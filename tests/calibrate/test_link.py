"""The host's serial link to the base station: corrupted bytes are skipped and counted, missing
or vanished ports and silent or busy base stations are one-line errors. The bytes go through
pyserial: loop:// ports and the pseudo-terminal of the simulated base station."""
from __future__ import annotations

import os
import random

import pytest
import serial
from cobs import cobs

from uwbloc.calibrate.errors import CalibrationError
from uwbloc.calibrate.link import BaseStationLink, LocalizeRequest
from uwbloc.protocol import SerialAnchorRange, SerialLocalizeDone, encode_frame
from uwbloc.scenario import load_scenario
from uwbloc.sim.serial_link import SerialFaults, SimSerialPort

ARENA = load_scenario(None).arena
REQ = LocalizeRequest(session=9, anchor_ids=(1, 2, 3, 4, 5, 6), rangings=3, pair_timeout_ms=30)


def loop_link() -> BaseStationLink:
    return BaseStationLink(serial.serial_for_url("loop://", timeout=0.01), "loop://")


def frames(n: int) -> list[bytes]:
    return [encode_frame(SerialAnchorRange(session=1, initiator=1 + i % 6, responder=1 + (i + 1) % 6, index=i % 256,
                                           distance_mm=1000 + i)) for i in range(n)]


def read_all(link: BaseStationLink, data: bytes) -> list[object]:
    link.port.write(data)
    out: list[object] = []
    for _ in range(20):
        got = link.read()
        out += got
        if not got and not link.port.in_waiting:
            break
    return out


def delivered_by_delimiters(stream: bytes, intact: set[bytes]) -> int:
    """Oracle: a frame can be delivered only if its exact bytes sit between two 0x00."""
    return sum(1 for chunk in stream.split(b"\x00") if chunk + b"\x00" in intact)


def test_random_bytes_cut_frames_and_flipped_bits_are_skipped_and_counted() -> None:
    rng = random.Random(4)
    good = frames(300)
    stream = bytearray()
    kinds = {"garbage": 0, "cut": 0, "flip": 0}
    for f in good:
        r = rng.random()
        if r < 0.15:
            stream += bytes(rng.randrange(256) for _ in range(rng.randint(1, 12)))
            kinds["garbage"] += 1
        elif r < 0.3:
            f = f[:rng.randrange(1, len(f) - 1)]  # cut: its tail and terminator never come
            kinds["cut"] += 1
        elif r < 0.45:
            b = bytearray(f)
            b[rng.randrange(len(b) - 1)] ^= 1 << rng.randrange(8)
            f = bytes(b)
            kinds["flip"] += 1
        stream += f
    stream += good[0]  # a clean frame after it all: the reader is back in step
    link = loop_link()
    msgs = read_all(link, bytes(stream))
    expect = delivered_by_delimiters(bytes(stream), set(good))
    assert len(msgs) == expect and expect > 100  # 45 % of the frames were hit, and a cut takes the next along
    assert msgs[-1] == SerialAnchorRange.decode(cobs.decode(good[0][:-1])[:-2])
    sent = {SerialAnchorRange.decode(cobs.decode(f[:-1])[:-2]) for f in good}
    assert all(m in sent for m in msgs)                      # nothing corrupted got through
    s = link.reader.stats
    assert s.frames == len(msgs)
    assert s.dropped > 0.5 * sum(kinds.values())             # most faults cost a counted frame
    assert s.crc > 0 and s.garbage + s.truncated + s.unknown_type + s.oversized > 0


def test_every_single_bit_flip_is_caught() -> None:
    link = loop_link()
    f = frames(1)[0]
    for bit in range(8 * (len(f) - 1)):  # every bit but the terminator's
        b = bytearray(f)
        b[bit // 8] ^= 1 << (bit % 8)
        assert not [m for m in read_all(link, bytes(b) + b"\x00") if m == read_all(loop_link(), f)[0]]
    assert link.reader.stats.frames == 0
    assert len(read_all(link, f)) == 1  # and it still reads the next good one


def test_a_missing_port_is_one_error() -> None:
    with pytest.raises(CalibrationError, match=r"^/dev/ttyNONE0: cannot open the serial port \(No such file or "
                                               r"directory\)$"):
        BaseStationLink.open("/dev/ttyNONE0")


def test_a_port_without_a_base_station_is_one_error() -> None:
    master, slave = os.openpty()
    try:
        with BaseStationLink.open(os.ttyname(slave)) as link:
            with pytest.raises(CalibrationError, match="no status from the base station after 2 requests"):
                link.status(timeout_s=0.1, tries=2)
    finally:
        os.close(master)
        os.close(slave)


def test_calibration_through_the_pseudo_terminal_survives_a_noisy_line() -> None:
    with SimSerialPort(ARENA, SerialFaults(0.05, 0.05, 0.05, seed=3)) as sim:
        with BaseStationLink.open(sim.path) as link:
            link.check_ready()
            run = link.localize(REQ)
        assert sim.error is None and sum(sim.corrupted.values()) > 5
    assert run.final is not None or run.final_lost
    assert len(run.readings) > 0.6 * run.expected
    assert run.frames.dropped > 0 and run.frames.frames > len(run.readings)


def test_a_lost_final_report_is_recovered_by_asking_for_status() -> None:
    def drop_final(frame: bytes) -> bytes:
        msg = cobs.decode(frame[:-1])[:-2]
        return b"" if msg[0] == SerialLocalizeDone.ID and msg[-1] == 1 else frame

    with SimSerialPort(ARENA, to_host=drop_final) as sim:
        with BaseStationLink.open(sim.path) as link:
            run = link.localize(REQ)
    assert run.final is None and run.final_lost
    assert run.missing == () and len(run.readings) > 0.8 * run.expected


def test_a_lost_start_request_is_sent_again() -> None:
    lost: list[bytes] = []

    def lose_first_start(data: bytes) -> bytes:
        start = encode_frame(REQ.start_message())
        if start in data and not lost:
            lost.append(start)
            return data.replace(start, b"")
        return data

    with SimSerialPort(ARENA, to_base=lose_first_start) as sim:
        with BaseStationLink.open(sim.path) as link:
            run = link.localize(REQ)
    assert lost and run.final is not None and run.final.answered_mask == 0b111111


def test_a_busy_base_station_is_refused() -> None:
    with SimSerialPort(ARENA) as sim:
        with BaseStationLink.open(sim.path) as link:
            link.send(LocalizeRequest(session=1, anchor_ids=REQ.anchor_ids, rangings=50).start_message())
            with pytest.raises(CalibrationError, match="busy with another self-localization"):
                link.check_ready()
            with pytest.raises(CalibrationError, match=r"refused to start the self-localization \(STATE\)"):
                link.localize(REQ)


def test_an_unplugged_port_mid_run_is_one_error() -> None:
    sim = SimSerialPort(ARENA)
    with sim:
        with BaseStationLink.open(sim.path) as link:
            def unplug(run: object) -> None:
                if len(run.readings) > 20:  # type: ignore[attr-defined]
                    sim.close()
            with pytest.raises(CalibrationError, match="the serial port went away"):
                link.localize(LocalizeRequest(session=2, anchor_ids=REQ.anchor_ids, rangings=40), unplug)


def test_silence_after_the_start_is_one_error() -> None:
    with SimSerialPort(ARENA, to_host=lambda frame: b"") as sim:  # the base station's output is lost
        with BaseStationLink.open(sim.path) as link:
            req = LocalizeRequest(session=3, anchor_ids=REQ.anchor_ids, rangings=2, idle_timeout=1.5)
            with pytest.raises(CalibrationError, match=r"went silent for \d+ s after 0 of 60 readings"):
                link.localize(req)
