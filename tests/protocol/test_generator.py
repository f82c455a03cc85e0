"""The generator: refusals of bad specs (clear message, non-zero exit, no traceback), the model
of the real spec, fingerprints, determinism and freshness of every output."""
from __future__ import annotations

import copy
import os
import subprocess
import sys
from pathlib import Path
from collections.abc import Callable
from typing import Any

import pytest
import yaml

from .proto_helpers import PROTOCOL, ROOT, SPEC

from uwbloc_gen import BANNER, model  # noqa: E402  (path set up by proto_helpers)

GENERATE = PROTOCOL / "generate.py"

BASE: dict[str, Any] = {
    "version": 1,
    "constants": {"LIMIT": {"value": 4, "doc": "a limit"}},
    "errors": {"OK": {"value": 0}, "SHORT": {"value": -1}, "RANGE": {"value": -4}},
    "enums": {"t_type": {"values": {"A": 1, "B": 2}}, "kind": {"values": {"X": 1, "Y": 2}}},
    "flags": {"f": {"bits": {"ONE": {"value": 1}, "TWO": {"value": 2}}}},
    "links": {
        "t": {"max_size": 8, "discriminator": {"name": "type", "type": "u8", "enum": "t_type"}},
        "h": {"max_size": 16, "header": "hdr16", "discriminator": {"name": "type", "type": "u8", "enum": "kind"}},
    },
    "structs": {
        "pair": {"fields": [{"name": "a", "type": "u8"}, {"name": "b", "type": "u16"}]},
        "hdr16": {"fields": [{"name": "magic", "type": "u16", "const": 0xBEEF}, {"name": "n", "type": "u8"}]},
    },
    "messages": [
        {"name": "t_a", "link": "t", "id": "A", "fields": [{"name": "x", "type": "u8"}]},
        {"name": "h_x", "link": "h", "id": "X", "fields": [{"name": "p", "type": "pair", "count": 2}]},
    ],
}


def spec_with(change: Callable[[dict[str, Any]], None]) -> dict[str, Any]:
    s = copy.deepcopy(BASE)
    change(s)
    return s


def field(s: dict[str, Any], **kw: Any) -> None:
    s["messages"][0]["fields"].append(kw)


def msg(s: dict[str, Any], **kw: Any) -> None:
    s["messages"].append(kw)


REFUSALS: list[tuple[str, Callable[[dict[str, Any]], None], list[str]]] = [
    ("too big for the link", lambda s: field(s, name="big", type="u8", count=7),
     ["message t_a", "9 bytes", "max_size 8"]),
    ("too big through a header", lambda s: s["messages"][1]["fields"].append({"name": "q", "type": "u64"}),
     ["message h_x", "max_size 16"]),
    ("duplicate message name", lambda s: msg(s, name="t_a", link="t", id="B", fields=[]),
     ["message t_a", "duplicate name"]),
    ("message named like a struct", lambda s: s["structs"].update(t_b={"fields": [{"name": "z", "type": "u8"}]})
     or msg(s, name="t_b", link="t", id="B", fields=[]), ["message t_b", "already a struct"]),
    ("duplicate id", lambda s: msg(s, name="t_b", link="t", id="A", fields=[]),
     ["message t_b", "duplicate id A", "t_a"]),
    ("id not in the enum", lambda s: msg(s, name="t_b", link="t", id="C", fields=[]),
     ["message t_b", "id 'C'", "t_type"]),
    ("numeric id not in the enum", lambda s: msg(s, name="t_b", link="t", id=9, fields=[]), ["message t_b", "id 9"]),
    ("unknown link", lambda s: msg(s, name="t_b", link="radio", id="B", fields=[]), ["message t_b", "unknown link"]),
    ("name without link prefix", lambda s: msg(s, name="other", link="t", id="B", fields=[]),
     ["message other", "t_..."]),
    ("unknown type", lambda s: field(s, name="y", type="u24"), ["message t_a, field y", "unknown type 'u24'"]),
    ("unknown enum", lambda s: field(s, name="y", type="u8", enum="colour"), ["field y", "unknown enum 'colour'"]),
    ("unknown flags", lambda s: field(s, name="y", type="u8", flags="g"), ["field y", "unknown flags 'g'"]),
    ("unknown discriminator enum", lambda s: s["links"]["t"]["discriminator"].update(enum="nope"),
     ["link t, discriminator", "unknown enum 'nope'"]),
    ("unknown header", lambda s: s["links"]["t"].update(header="nohdr"), ["link t", "unknown header struct"]),
    ("const too big", lambda s: field(s, name="y", type="u8", const=256), ["field y", "const 256", "u8"]),
    ("const negative for unsigned", lambda s: field(s, name="y", type="u16", const=-1), ["field y", "const -1"]),
    ("min below type", lambda s: field(s, name="y", type="u8", min=-1), ["field y", "min -1", "u8"]),
    ("max above type", lambda s: field(s, name="y", type="i8", max=128), ["field y", "max 128", "i8"]),
    ("min above max", lambda s: field(s, name="y", type="u8", min=5, max=4), ["field y", "min 5 > max 4"]),
    ("non-integer bound", lambda s: field(s, name="y", type="u8", max=1.5), ["field y", "max 1.5"]),
    ("f32 bound not exact", lambda s: field(s, name="y", type="f32", max=0.1), ["field y", "f32"]),
    ("const with min", lambda s: field(s, name="y", type="u8", const=1, min=0), ["field y", "const excludes"]),
    ("enum with max", lambda s: field(s, name="y", type="u8", enum="kind", max=1), ["field y", "min/max"]),
    ("float enum", lambda s: field(s, name="y", type="f32", enum="kind"), ["field y", "f32"]),
    ("enum value does not fit",
     lambda s: s["enums"].update(big={"values": {"HUGE": 300}}) or field(s, name="y", type="u8", enum="big"),
     ["field y", "HUGE", "u8"]),
    ("flags do not fit",
     lambda s: s["flags"].update(wide={"bits": {"HI": {"value": 256}}}) or field(s, name="y", type="u8", flags="wide"),
     ["field y", "wide"]),
    ("duplicate field", lambda s: field(s, name="x", type="u8"), ["field x", "duplicate field"]),
    ("reserved field", lambda s: field(s, name="type", type="u8"), ["field type", "reserved"]),
    ("header name as field", lambda s: field(s, name="hdr", type="u8"), ["field hdr", "reserved"]),
    ("keyword field", lambda s: field(s, name="class", type="u8"), ["field class", "reserved"]),
    ("bad identifier", lambda s: field(s, name="Bad", type="u8"), ["field Bad", "lower_snake_case"]),
    ("unknown field key", lambda s: field(s, name="y", type="u8", mx=3), ["field y", "unknown key(s): mx"]),
    ("count zero", lambda s: field(s, name="y", type="u8", count=0), ["field y", "count"]),
    ("const array", lambda s: field(s, name="y", type="u8", count=2, const=1), ["field y", "const arrays"]),
    ("struct with bounds", lambda s: field(s, name="y", type="pair", max=1), ["field y", "struct field"]),
    ("duplicate enum value", lambda s: s["enums"]["kind"]["values"].update(Z=1), ["enum kind", "duplicate value 1"]),
    ("enum beyond C int", lambda s: s["enums"]["kind"]["values"].update(Z=1 << 31), ["enum kind.Z", "C int"]),
    ("discriminator enum beyond u8", lambda s: s["enums"]["t_type"]["values"].update(C=256), ["link t", "outside u8"]),
    ("discriminator not u8", lambda s: s["links"]["t"]["discriminator"].update(type="u16"), ["link t", "must be u8"]),
    ("flag not a single bit", lambda s: s["flags"]["f"]["bits"].update(THREE={"value": 3}),
     ["flags f.THREE", "single bit"]),
    ("flag used twice", lambda s: s["flags"]["f"]["bits"].update(AGAIN={"value": 2}), ["flags f.AGAIN", "used twice"]),
    ("struct recursion", lambda s: s["structs"]["pair"]["fields"].append({"name": "me", "type": "pair"}),
     ["struct pair", "contains itself"]),
    ("empty struct", lambda s: s["structs"].update(none={"fields": []}), ["struct none", "no fields"]),
    ("constant clashes with enum macro", lambda s: s["constants"].update(KIND_X={"value": 1}),
     ["constant KIND_X", "enum kind"]),
    ("OK not zero", lambda s: s["errors"].update(OK={"value": -3}), ["error OK"]),
    ("positive error", lambda s: s["errors"].update(BAD={"value": 5}), ["error BAD", "negative"]),
    ("duplicate error value", lambda s: s["errors"].update(AGAIN={"value": -1}), ["error AGAIN", "duplicate value -1"]),
    ("unknown top-level key", lambda s: s.update(extras={}), ["unknown key(s): extras"]),
    ("missing messages", lambda s: s.pop("messages"), ["missing key(s): messages"]),
    ("bad version", lambda s: s.update(version=0), ["version"]),
    ("doc closing a C comment", lambda s: s["messages"][0].update(doc="evil */ code"), ["message t_a", "*/"]),
    ("count names no constant", lambda s: field(s, name="y", type="u8", count="NOPE"), ["field y: count", "'NOPE'"]),
    ("max names no constant", lambda s: field(s, name="y", type="u8", max="LIMITS"), ["field y: max", "'LIMITS'"]),
    ("constant too big as a count", lambda s: s["constants"].update(HUGE={"value": 300})
     or field(s, name="y", type="u8", count="HUGE"), ["field y", "count"]),
    ("parameter named like a constant", lambda s: s.update(parameters={"LIMIT": {"value": 1}}),
     ["constant LIMIT", "duplicate"]),
    ("negative-free parameter name", lambda s: s.update(parameters={"bad": {"value": 1}}), ["parameter bad"]),
]


def test_base_spec_is_valid() -> None:
    s = model.build(copy.deepcopy(BASE), "t.yaml")
    assert [m.size for m in s.messages] == [2, 10]
    assert s.message("h_x").fields[0].offset == 4


@pytest.mark.parametrize(("why", "change", "expect"), REFUSALS, ids=[r[0] for r in REFUSALS])
def test_refuses_bad_spec(why: str, change: Callable[[dict[str, Any]], None], expect: list[str]) -> None:
    with pytest.raises(model.SpecError) as e:
        model.build(spec_with(change), "t.yaml")
    text = str(e.value)
    assert text.startswith("t.yaml: ")
    for part in expect:
        assert part in text, (why, text)


def test_yaml_boolean_keys_are_refused() -> None:
    text = yaml.safe_dump(BASE).replace("X: 1", "ON: 1")
    with pytest.raises(model.SpecError, match="quote it"):
        model.loads(text, "t.yaml")
    with pytest.raises(model.SpecError, match="not valid YAML"):
        model.loads("version: [1", "t.yaml")


def test_cli_refusal_exits_nonzero_without_traceback(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(spec_with(lambda s: field(s, name="big", type="u8", count=7))))
    res = subprocess.run([sys.executable, str(GENERATE), "--spec", str(bad), "--root", str(tmp_path)],
                         capture_output=True, text=True)
    assert res.returncode == 1
    assert "Traceback" not in res.stderr and "message t_a" in res.stderr and "max_size 8" in res.stderr
    assert not (tmp_path / "firmware").exists()  # nothing written


# --------------------------------------------------------------------------------------------
# The real spec


def test_real_spec_layout() -> None:
    s = model.load(str(SPEC))
    sizes = {m.name: m.size for m in s.messages}
    assert sizes["app_distances"] == 30 and sizes["uwb_report"] == 26 and sizes["serial_status_request"] == 1
    assert all(m.size <= m.link.max_size for m in s.messages)
    d = s.message("app_distances")
    assert [(f.name, f.offset) for f in d.fields] == [("seq", 1), ("page", 2), ("anchor_total", 3),
                                                      ("newest_age_ms", 4), ("entries", 6)]
    r = s.message("uwb_report")
    assert r.type_offset == 9 and r.header is not None and r.header.struct.name == "mac_header"
    assert len({m.fingerprint for m in s.messages}) == len(s.messages)
    for m in s.messages:
        fp = m.fingerprint.to_bytes(4, "big")
        assert m.crc_extra == fp[0] ^ fp[1] ^ fp[2] ^ fp[3]


def test_counts_and_bounds_may_name_a_constant() -> None:
    def change(s: dict[str, Any]) -> None:
        field(s, name="n", type="u8", max="LIMIT")
        field(s, name="ids", type="u8", count="LIMIT")
    m = model.build(spec_with(change), "t.yaml").messages[0]
    f = {x.name: x for x in m.fields}
    assert f["n"].max == f["n"].check_max == 4 and f["ids"].count == 4 and m.size == 1 + 1 + 1 + 4


def test_real_spec_counts_agree_with_its_constants() -> None:
    s = model.load(str(SPEC))
    const = {c.name: c.value for c in s.constants}
    fields = {(m.name, f.name): f for m in s.messages for f in m.fields}
    assert fields[("app_distances", "entries")].count == const["DISTANCES_PER_PAGE"]
    assert fields[("app_stats", "entries")].count == const["STATS_PER_PAGE"]
    for key in [("app_config_set", "anchor_ids"), ("uwb_localize", "anchor_ids"),
                ("serial_start_localize", "anchor_ids")]:
        assert fields[key].count == const["MAX_ANCHORS"], key
    for key in [("app_distances", "anchor_total"), ("app_stats", "anchor_total"), ("app_config_set", "anchor_count"),
                ("uwb_localize", "anchor_count"), ("serial_start_localize", "anchor_count")]:
        assert fields[key].max == const["MAX_ANCHORS"], key
    # a mask has one bit per anchor of a run
    for key in [("uwb_localize", "done_mask"), ("uwb_localize_done", "missing_mask"),
                ("serial_localize_done", "answered_mask")]:
        assert 8 * fields[key].size >= const["MAX_ANCHORS"], key
    # anchor ids are the Crazyflie's, 0-255: every field that carries one holds all of them
    for key in [("uwb_anchor_range", "initiator"), ("uwb_anchor_range", "responder"), ("uwb_localize_done", "anchor"),
                ("serial_anchor_range", "initiator"), ("serial_localize_done", "anchor")]:
        assert (fields[key].lo, fields[key].hi) == (0, 255), key
    assert (fields[("app_config_set", "anchor_ids")].lo, fields[("app_config_set", "anchor_ids")].hi) == (0, 255)
    assert s.structs["mac_header"].fields[0].const == const["FRAME_CONTROL_DATA"]


def test_the_address_plan_keeps_anchors_tags_base_and_broadcast_apart() -> None:
    const = {c.name: c.value for c in model.load(str(SPEC)).constants}
    anchors = set(range(const["ADDR_ANCHOR_BASE"], const["ADDR_ANCHOR_BASE"] + 256))
    tags = set(range(const["ADDR_TAG_BASE"], const["ADDR_TAG_BASE"] + 256))
    special = {const["ADDR_BASE_STATION"], const["ADDR_BROADCAST"], 0xFFFE}  # 0xFFFE: 802.15.4 "no short address"
    assert not anchors & tags and not (anchors | tags) & special
    assert max(anchors | tags | special) <= 0xFFFF


def _fp(change: Callable[[dict[str, Any]], None]) -> tuple[int, int, int]:
    s = model.build(spec_with(change), "t.yaml")
    m = s.messages[1]
    return m.fingerprint, m.crc_extra, s.spec_hash


def test_fingerprint_covers_layout_not_docs() -> None:
    base = _fp(lambda s: None)
    assert _fp(lambda s: s["messages"][1].update(doc="reworded")) == base
    assert _fp(lambda s: s["structs"]["pair"].update(doc="reworded")) == base
    changed = [
        lambda s: s["structs"]["pair"]["fields"][1].update(type="i16"),  # a nested type
        lambda s: s["structs"]["pair"]["fields"][0].update(name="aa"),  # a nested name
        lambda s: s["messages"][1]["fields"][0].update(count=1),  # a count
        lambda s: s["structs"]["hdr16"]["fields"][0].update(const=0xBEEE),  # the header's constant
        lambda s: s["messages"][1].update(name="h_y"),  # the name
    ]
    for change in changed:
        fp, _, spec_hash = _fp(change)
        assert fp != base[0] and spec_hash != base[2]
    # A range change is no layout change, but the spec hash still notices it.
    fp, _, spec_hash = _fp(lambda s: s["structs"]["pair"]["fields"][0].update(max=9))
    assert fp == base[0] and spec_hash != base[2]


# --------------------------------------------------------------------------------------------
# Outputs


def _render() -> dict[str, str]:
    import generate  # protocol/generate.py, on the path through proto_helpers

    return generate.render(generate.load_spec(SPEC, "protocol/uwbloc.yaml"))


def test_outputs_are_fresh() -> None:
    outputs = _render()
    assert set(outputs) == {
        "firmware/common/include/uwbloc/proto/proto_common.h", "firmware/common/include/uwbloc/proto/proto_uwb.h",
        "firmware/common/include/uwbloc/proto/proto_app.h", "firmware/common/include/uwbloc/proto/proto_serial.h",
        "host/uwbloc/core/proto_cdef.h", "host/uwbloc/protocol/generated.py", "protocol/golden_vectors.json"}
    for rel, text in outputs.items():
        assert (ROOT / rel).read_text(encoding="utf-8") == text, f"{rel} is stale: run python protocol/generate.py"
        assert BANNER in text.splitlines()[0] or BANNER in text.splitlines()[1], rel


def test_generation_is_deterministic(tmp_path: Path) -> None:
    runs = []
    for seed in ("0", "1"):
        out = tmp_path / seed
        env = dict(os.environ, PYTHONHASHSEED=seed)
        res = subprocess.run([sys.executable, str(GENERATE), "--root", str(out)], capture_output=True, text=True,
                             env=env)
        assert res.returncode == 0, res.stderr
        runs.append({p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()})
    assert runs[0] == runs[1] and len(runs[0]) == 7
    check = subprocess.run([sys.executable, str(GENERATE), "--check"], capture_output=True, text=True)
    assert check.returncode == 0, check.stderr


def _paths(obj: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix] if prefix else []
    if isinstance(obj, dict):
        for k, v in obj.items():
            out += _paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out += _paths(v, prefix + (i,))
    return out


JUNK = [None, -1, 0, 1 << 70, 1.5, float("nan"), "x", "u8", "A", [], {}, [1], {"name": 1}, True]


def test_any_malformed_spec_gives_a_spec_error_not_a_crash() -> None:
    """Every single-value corruption of a valid spec either still builds or is refused with a
    SpecError; nothing else may escape (the CLI would print a traceback)."""
    import random

    rnd = random.Random(5)
    paths = _paths(BASE)
    outcomes = {"built": 0, "refused": 0}
    for path in paths:
        for junk in rnd.sample(JUNK, 5):
            s = copy.deepcopy(BASE)
            target = s
            for key in path[:-1]:
                target = target[key]
            target[path[-1]] = copy.deepcopy(junk)
            try:
                model.build(s, "t.yaml")
                outcomes["built"] += 1
            except model.SpecError as exc:
                assert str(exc).startswith("t.yaml"), exc
                outcomes["refused"] += 1
    assert outcomes["refused"] > outcomes["built"] > 0
