"""The deck's app-channel server: every request the host sends, every reply within 30 bytes."""
from __future__ import annotations

import pytest

from uwbloc.core.engines import TagEngine, TagSettings
from uwbloc.protocol import (AppAttitude, AppConfig, AppConfigSet, AppDistances, AppError, AppPoll, AppStats,
                             DistFlag, ErrorCode, PollKind, decode_app)

from .test_engines import PAN, TAG, ScriptedRadio


def tag_with(ids: tuple[int, ...], **kw: int) -> TagEngine:
    return TagEngine(ScriptedRadio(), TagSettings(pan_id=PAN, address=TAG, anchor_ids=ids, **kw))


def poll(tag: TagEngine, what: PollKind, page: int = 0, now: int = 0, attitude=None,  # type: ignore[no-untyped-def]
         seen: int = 0):
    reply = tag.handle_app(AppPoll(what=what, page=page, seen_seq=seen).encode(), now, attitude)
    assert len(reply) <= 30
    return decode_app(reply)


def feed(tag: TagEngine, index: int, mm: int, now: int) -> None:
    from uwbloc._core import ffi, lib
    assert lib.dist_table_update(ffi.addressof(tag.ctx.table), index, mm, now) == 0


def test_distances_are_paged_six_per_reply() -> None:
    tag = tag_with(tuple(range(1, 9)))
    for i in range(8):
        feed(tag, i, 1000 * (i + 1), 10_000 + 1000 * i)
    p0 = poll(tag, PollKind.DISTANCES, 0, now=30_000)
    p1 = poll(tag, PollKind.DISTANCES, 1, now=30_000)
    assert isinstance(p0, AppDistances) and (p0.page, p0.anchor_total) == (0, 8)
    assert [e.distance_mm for e in p0.entries] == [1000, 2000, 3000, 4000, 5000, 6000]
    assert [e.distance_mm for e in p1.entries] == [7000, 8000, 0, 0, 0, 0]
    assert p0.entries[0].age_ms == 20 and p1.entries[1].age_ms == 13
    assert p1.newest_age_ms == 13
    assert all(e.flags & DistFlag.FRESH for e in p0.entries)
    again = poll(tag, PollKind.DISTANCES, 0, now=31_000, seen=p0.seq)
    assert not any(e.flags & DistFlag.FRESH for e in again.entries)  # the host has seen them
    err = poll(tag, PollKind.DISTANCES, 2)
    assert isinstance(err, AppError) and err.code == ErrorCode.RANGE


def test_a_reading_survives_a_lost_reply() -> None:
    """FRESH clears only when the host names the reply that carried it (app_poll.seen_seq)."""
    tag = tag_with((0, 255))
    feed(tag, 0, 1500, 1000)
    first = poll(tag, PollKind.DISTANCES, now=2000, seen=0)
    assert first.entries[0].flags & DistFlag.FRESH
    lost = poll(tag, PollKind.DISTANCES, now=17_000, seen=0)  # this reply never reaches the host
    assert lost.entries[0].flags & DistFlag.FRESH  # the host never said it saw `first`
    feed(tag, 1, 2500, 18_000)
    # the host got `first` only: it names it, the reading of anchor 0 is no longer new, but the
    # reading of anchor 255 that only the lost reply carried still is
    again = poll(tag, PollKind.DISTANCES, now=32_000, seen=first.seq)
    assert not again.entries[0].flags & DistFlag.FRESH and again.entries[1].flags & DistFlag.FRESH
    assert poll(tag, PollKind.DISTANCES, now=47_000, seen=again.seq).entries[1].flags & DistFlag.FRESH == 0
    # a new reading after a reply is FRESH again whatever the host names
    feed(tag, 0, 1600, 48_000)
    assert poll(tag, PollKind.DISTANCES, now=50_000, seen=again.seq).entries[0].flags & DistFlag.FRESH


def test_stats_and_config_and_attitude() -> None:
    tag = tag_with((3, 1, 2), threshold_mm=300, rho_permille=500)
    feed(tag, 0, 1000, 1)
    feed(tag, 0, 0, 2)
    feed(tag, 0, 5000, 3)
    s0, s1 = poll(tag, PollKind.STATS, 0), poll(tag, PollKind.STATS, 1)
    assert isinstance(s0, AppStats) and s0.anchor_total == 3
    assert [(e.anchor_id, e.rangings, e.failures, e.corrections) for e in s0.entries] == [(3, 3, 1, 1), (1, 0, 0, 0)]
    assert s1.entries[0].anchor_id == 2 and s1.entries[1] == type(s1.entries[1])()  # unused slot
    cfg = poll(tag, PollKind.CONFIG)
    assert isinstance(cfg, AppConfig) and cfg.anchor_ids[:3] == (3, 1, 2) and cfg.anchor_count == 3
    assert (cfg.threshold_mm, cfg.rho_permille) == (300, 500)
    att = poll(tag, PollKind.ATTITUDE, attitude=(7, 1234, 1.5, -2.25, 90.0))
    assert isinstance(att, AppAttitude)
    assert (att.seq, att.t_ms, att.roll_deg, att.pitch_deg, att.yaw_deg) == (7, 1234, 1.5, -2.25, 90.0)
    assert isinstance(poll(tag, PollKind.ATTITUDE), AppError)  # no attitude source


def test_config_set_replaces_the_anchors() -> None:
    tag = tag_with((1, 2, 3, 4))
    ids = (9, 255, 0, 6, 5) + (0,) * 11
    request = AppConfigSet(anchor_count=5, anchor_ids=ids, threshold_mm=100, rho_permille=300).encode()
    reply = decode_app(tag.handle_app(request, 0))
    assert isinstance(reply, AppConfig) and reply.anchor_ids[:5] == (9, 255, 0, 6, 5) and reply.threshold_mm == 100
    assert [e.anchor_id for e in tag.entries()] == [9, 255, 0, 6, 5]
    assert tag.table_settings["threshold_mm"] == 100  # the one copy the table uses and CONFIG reports


def test_config_set_refuses_a_repeated_anchor() -> None:
    tag = tag_with((1, 2))
    ids = (4, 0, 4) + (0,) * 13
    reply = decode_app(tag.handle_app(AppConfigSet(anchor_count=3, anchor_ids=ids).encode(), 0))
    assert isinstance(reply, AppError) and reply.code == ErrorCode.RANGE
    assert [e.anchor_id for e in tag.entries()] == [1, 2]


@pytest.mark.parametrize("request_bytes, code", [
    (b"", ErrorCode.SHORT),
    (b"\x01", ErrorCode.SHORT),
    (b"\x01\x01\x00\x00\x00", ErrorCode.LONG),
    (b"\x01\x09\x00\x00", ErrorCode.RANGE),    # no such poll kind
    (b"\x7f", ErrorCode.TYPE),
    (b"\x81" + bytes(29), ErrorCode.TYPE),  # a reply sent as a request
])
def test_bad_requests_get_an_error_reply(request_bytes: bytes, code: ErrorCode) -> None:
    tag = tag_with((1,))
    reply = decode_app(tag.handle_app(request_bytes, 0))
    assert isinstance(reply, AppError) and reply.code == code


def test_ranging_feeds_the_reply_end_to_end() -> None:
    from .test_engines import arena
    air, tag, _ = arena({1: 2.0, 2: 3.0})
    air.run_until(0.03)
    d = poll(tag.engine, PollKind.DISTANCES, 0, now=air.now_us())
    assert abs(d.entries[0].distance_mm - 2000) <= 5 and abs(d.entries[1].distance_mm - 3000) <= 5
    assert d.entries[0].flags & DistFlag.VALID


def test_config_reports_the_settings_the_table_runs_with() -> None:
    """One copy of the table's settings: a platform that changes them in the table (a param
    write) sees CONFIG report what every update uses. Before, the engine kept a second copy."""
    tag = tag_with((0, 1))
    tag.ctx.table.cfg.threshold_mm = 250
    tag.ctx.table.cfg.rho_permille = 400
    cfg = poll(tag, PollKind.CONFIG)
    assert (cfg.threshold_mm, cfg.rho_permille) == (250, 400)
    feed(tag, 0, 1000, 1)
    feed(tag, 0, 2000, 2)  # a jump of 1000 mm > 250: limited with rho 0.4
    assert tag.entries()[0].value_mm == 1400 and tag.entries()[0].corrections == 1
