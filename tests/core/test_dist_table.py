"""Onboard bad-reading handling (seed 5.3.2): zero-replacement and the eq. 5.2 correction."""
from __future__ import annotations

from uwbloc._core import ffi, lib
from uwbloc.protocol import DistFlag


def table(ids: list[int], threshold_mm: int = 0, rho_permille: int = 1000, stale_us: int = 0):  # type: ignore[no-untyped-def]
    t = ffi.new("struct dist_table *")
    cfg = ffi.new("struct dist_table_config *", {"threshold_mm": threshold_mm, "rho_permille": rho_permille,
                                                 "stale_us": stale_us})
    assert lib.dist_table_init(t, cfg, ids, len(ids)) == 0
    return t


def test_zero_is_replaced_by_the_last_valid_value() -> None:
    t = table([1, 2])
    assert lib.dist_table_update(t, 0, 0, 10) == 0  # failure before any success
    assert t.entry[0].value_mm == 0 and not t.entry[0].flags & DistFlag.VALID
    lib.dist_table_update(t, 0, 2500, 20)
    lib.dist_table_update(t, 0, 0, 30)
    lib.dist_table_update(t, 0, 0, 40)
    e = t.entry[0]
    assert e.value_mm == 2500 and (e.rangings, e.failures) == (4, 3)
    assert e.flags & DistFlag.REPLACED and e.flags & DistFlag.VALID
    assert e.success_us == 20 and t.seq == 4
    lib.dist_table_update(t, 0, 2600, 50)
    assert t.entry[0].value_mm == 2600 and not t.entry[0].flags & DistFlag.REPLACED


def test_eq_5_2_limits_jumps_beyond_the_threshold() -> None:
    t = table([7], threshold_mm=200, rho_permille=250)
    lib.dist_table_update(t, 0, 3000, 1)
    lib.dist_table_update(t, 0, 3150, 2)  # within delta-d: taken as is
    assert t.entry[0].value_mm == 3150 and not t.entry[0].flags & DistFlag.CORRECTED
    lib.dist_table_update(t, 0, 4350, 3)  # +1200 > 200: d = 3150 + 0.25 * 1200
    assert t.entry[0].value_mm == 3450 and t.entry[0].flags & DistFlag.CORRECTED
    lib.dist_table_update(t, 0, 2650, 4)  # -800: d = 3450 - 0.25 * 800
    assert t.entry[0].value_mm == 3250 and t.entry[0].corrections == 2


def test_threshold_zero_disables_the_correction() -> None:
    t = table([7], threshold_mm=0, rho_permille=100)
    lib.dist_table_update(t, 0, 1000, 1)
    lib.dist_table_update(t, 0, 9000, 2)
    assert t.entry[0].value_mm == 9000 and t.entry[0].corrections == 0


def test_age_freshness_and_staleness() -> None:
    t = table([1, 2, 3], stale_us=300_000)
    lib.dist_table_update(t, 1, 1234, 1_000_000)
    assert lib.dist_table_age_ms(t, 1, 1_042_999, 255) == 42
    assert lib.dist_table_age_ms(t, 1, 9_000_000, 255) == 255
    assert lib.dist_table_age_ms(t, 0, 1_000_000, 255) == 255  # never valid
    assert lib.dist_table_flags(t, 1, 1_100_000) & DistFlag.FRESH
    assert not lib.dist_table_flags(t, 1, 1_100_000) & DistFlag.STALE
    assert lib.dist_table_flags(t, 1, 1_300_001) & DistFlag.STALE
    assert lib.dist_table_flags(t, 0, 1_000_000) & DistFlag.STALE
    lib.dist_table_seen(t, 0, 3, t.seq)  # no reply carried it yet: still FRESH
    assert t.entry[1].flags & DistFlag.FRESH
    lib.dist_table_reported(t, 0, 3, 77)
    lib.dist_table_seen(t, 0, 3, 76)  # the host names another reply
    assert t.entry[1].flags & DistFlag.FRESH
    lib.dist_table_seen(t, 0, 3, 77)
    assert not t.entry[1].flags & DistFlag.FRESH and t.entry[1].flags & DistFlag.VALID


def test_bad_arguments() -> None:
    t = table([1])
    assert lib.dist_table_update(t, 1, 5, 0) == lib.UWBLOC_ERR_ARG
    cfg = ffi.new("struct dist_table_config *", {"rho_permille": 1001})
    assert lib.dist_table_init(t, cfg, [1], 1) == lib.UWBLOC_ERR_RANGE
    assert lib.dist_table_init(t, cfg, list(range(17)), 17) == lib.UWBLOC_ERR_ARG
