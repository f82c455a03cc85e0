"""Parse and validate the packet spec once into a model that every emitter formats.

Everything that needs arithmetic lives here: offsets, sizes, effective value ranges, defaults,
fingerprints and the spec hash. A spec the model cannot turn into correct code on every target
is refused with a `SpecError` that names the offending message/struct/field.
"""
from __future__ import annotations

import hashlib
import json
import keyword
import math
import re
import struct
from dataclasses import dataclass, field
from typing import Any, Collection, Union

import yaml


class SpecError(Exception):
    """The spec is invalid; the message says where and why."""


# --------------------------------------------------------------------------------------------
# Scalar types


@dataclass(frozen=True)
class Scalar:
    name: str
    size: int
    is_float: bool
    signed: bool
    lo: float | int  # representable range (floats: finite range of the format)
    hi: float | int
    struct_format: str  # Python `struct` format of one little-endian value

    @property
    def is_int(self) -> bool:
        return not self.is_float


def _int_scalar(name: str, size: int, signed: bool, char: str) -> Scalar:
    bits = 8 * size
    lo = -(1 << (bits - 1)) if signed else 0
    hi = (1 << (bits - 1)) - 1 if signed else (1 << bits) - 1
    return Scalar(name, size, False, signed, lo, hi, "<" + char)


F32_MAX = struct.unpack("<f", b"\xff\xff\x7f\x7f")[0]

SCALARS: dict[str, Scalar] = {
    s.name: s
    for s in (
        _int_scalar("u8", 1, False, "B"),
        _int_scalar("i8", 1, True, "b"),
        _int_scalar("u16", 2, False, "H"),
        _int_scalar("i16", 2, True, "h"),
        _int_scalar("u32", 4, False, "I"),
        _int_scalar("i32", 4, True, "i"),
        _int_scalar("u64", 8, False, "Q"),
        _int_scalar("i64", 8, True, "q"),
        Scalar("f32", 4, True, True, -F32_MAX, F32_MAX, "<f"),
        Scalar("f64", 8, True, True, -1.7976931348623157e308, 1.7976931348623157e308, "<d"),
    )
}

TRAILER_CRCS = ("kermit", "crc-ccitt-false")

# Names the emitters use themselves, or that are keywords in C or Python.
C_KEYWORDS = frozenset(
    "auto break case char const continue default do double else enum extern float for goto if "
    "inline int long register restrict return short signed sizeof static struct switch typedef "
    "union unsigned void volatile while bool true false".split()
)
RESERVED_FIELD_NAMES = frozenset({"hdr", "unused", "encode", "decode", "self"})

_LOWER = re.compile(r"^[a-z][a-z0-9_]*$")
_UPPER = re.compile(r"^[A-Z][A-Z0-9_]*$")


# --------------------------------------------------------------------------------------------
# Model objects


@dataclass(frozen=True)
class Constant:
    name: str
    value: int
    doc: str
    hex: bool  # written in hex in the spec: emitters keep it readable


@dataclass(frozen=True)
class ErrorDef:
    name: str
    value: int
    doc: str


@dataclass(frozen=True)
class EnumValue:
    name: str
    value: int
    hex: bool = False


@dataclass
class EnumDef:
    name: str
    doc: str
    values: list[EnumValue]

    @property
    def lo(self) -> int:
        return min(v.value for v in self.values)

    @property
    def hi(self) -> int:
        return max(v.value for v in self.values)

    def by_name(self, name: str) -> EnumValue | None:
        return next((v for v in self.values if v.name == name), None)


@dataclass(frozen=True)
class FlagBit:
    name: str
    value: int
    doc: str


@dataclass
class FlagsDef:
    name: str
    doc: str
    bits: list[FlagBit]

    @property
    def mask(self) -> int:
        m = 0
        for b in self.bits:
            m |= b.value
        return m


FieldType = Union[Scalar, "StructDef"]


@dataclass
class Field:
    name: str
    doc: str
    role: str  # "field", "header" (a link header struct) or "discriminator" (the type byte)
    type: FieldType
    count: int | None  # None: a single value; n: an array of n
    offset: int  # from the start of the enclosing struct or message
    elem_size: int
    const: int | None
    min: float | int | None  # as declared
    max: float | int | None
    enum: EnumDef | None
    flags: FlagsDef | None
    # Bounds a checker must test: None where the type cannot exceed them anyway.
    check_min: float | int | None = None
    check_max: float | int | None = None
    lo: float | int = 0  # valid range of one element (ints and floats)
    hi: float | int = 0
    default: float | int = 0  # a valid value for dataclass defaults

    @property
    def size(self) -> int:
        return self.elem_size * (self.count or 1)

    @property
    def is_struct(self) -> bool:
        return isinstance(self.type, StructDef)

    @property
    def scalar(self) -> Scalar:
        assert isinstance(self.type, Scalar)
        return self.type

    @property
    def struct(self) -> "StructDef":
        assert isinstance(self.type, StructDef)
        return self.type

    @property
    def is_member(self) -> bool:
        """Present in the C struct / Python dataclass (constants are written, not stored)."""
        return self.const is None

    @property
    def has_check(self) -> bool:
        """Decoding can reject a value of this field (struct fields: anywhere inside)."""
        if self.is_struct:
            return self.struct.has_check
        return (self.const is not None or self.check_min is not None or self.check_max is not None
                or self.enum is not None or self.flags is not None)

    @property
    def has_member_check(self) -> bool:
        """A stored value of this field can be out of range (what a _check function tests)."""
        if self.is_struct:
            return self.struct.has_member_check
        return self.const is None and (self.check_min is not None or self.check_max is not None
                                       or self.enum is not None or self.flags is not None)

    def element_offset(self, index: int) -> int:
        return self.offset + index * self.elem_size


@dataclass
class StructDef:
    name: str
    doc: str
    fields: list[Field]
    size: int = 0

    @property
    def members(self) -> list[Field]:
        return [f for f in self.fields if f.is_member]

    @property
    def needs_placeholder(self) -> bool:
        """C11 has no empty structs: one that stores nothing gets a dummy member."""
        return not self.members

    @property
    def has_check(self) -> bool:
        return any(f.has_check for f in self.fields)

    @property
    def has_member_check(self) -> bool:
        return any(f.has_member_check for f in self.fields)


@dataclass(frozen=True)
class Trailer:
    name: str
    size: int
    crc: str
    doc: str


@dataclass
class Link:
    name: str
    doc: str
    max_size: int
    header: StructDef | None
    disc_name: str
    disc_type: Scalar
    disc_enum: EnumDef
    trailer: Trailer | None
    messages: list["Message"] = field(default_factory=list)

    @property
    def type_offset(self) -> int:
        return self.header.size if self.header else 0

    @property
    def min_frame(self) -> int:
        """Bytes needed to read the type byte."""
        return self.type_offset + self.disc_type.size

    @property
    def largest_message(self) -> int:
        return max((m.size for m in self.messages), default=self.type_offset + self.disc_type.size)


@dataclass(frozen=True)
class Leaf:
    """One scalar on the wire, with its full path (for independent encoders and tests)."""

    path: tuple[str | int, ...]
    type: Scalar
    offset: int
    field: Field


@dataclass
class Message:
    name: str
    doc: str
    link: Link
    id_name: str
    id: int
    slots: list[Field]  # wire order: [header] discriminator fields...
    size: int = 0
    canonical: str = ""
    fingerprint: int = 0
    crc_extra: int = 0

    @property
    def header(self) -> Field | None:
        return next((s for s in self.slots if s.role == "header"), None)

    @property
    def discriminator(self) -> Field:
        return next(s for s in self.slots if s.role == "discriminator")

    @property
    def fields(self) -> list[Field]:
        """The message's own fields (what the spec lists), with absolute offsets."""
        return [s for s in self.slots if s.role == "field"]

    @property
    def members(self) -> list[Field]:
        """What the C struct / dataclass stores: the header, then non-constant fields."""
        return [s for s in self.slots if s.is_member and s.role != "discriminator"]

    @property
    def needs_placeholder(self) -> bool:
        return not self.members

    @property
    def type_offset(self) -> int:
        return self.discriminator.offset

    @property
    def class_name(self) -> str:
        return camel(self.name)

    def leaves(self) -> list[Leaf]:
        return _leaves(self.slots, 0, ())


def _leaves(fields: list[Field], base: int, prefix: tuple[str | int, ...]) -> list[Leaf]:
    out: list[Leaf] = []
    for f in fields:
        for i in range(f.count or 1):
            path = prefix + ((f.name, i) if f.count else (f.name,))
            off = base + f.element_offset(i)
            if f.is_struct:
                out.extend(_leaves(f.struct.fields, off, path))
            else:
                out.append(Leaf(path, f.scalar, off, f))
    return out


@dataclass
class Spec:
    source: str
    version: int
    constants: list[Constant]
    errors: list[ErrorDef]
    enums: dict[str, EnumDef]
    flags: dict[str, FlagsDef]
    links: dict[str, Link]
    structs: dict[str, StructDef]
    messages: list[Message]
    parameters: list[Constant] = field(default_factory=list)
    spec_hash: int = 0
    canonical: str = ""

    def message(self, name: str) -> Message:
        return next(m for m in self.messages if m.name == name)


def camel(name: str) -> str:
    return "".join(part.capitalize() for part in name.split("_") if part)


# --------------------------------------------------------------------------------------------
# Loading


class _HexInt(int):
    """An int written in hex in the YAML, so generated code can keep the spelling."""


class _Loader(yaml.SafeLoader):  # type: ignore[misc]  # PyYAML ships no types
    pass


def _construct_int(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> int:
    value = yaml.SafeLoader.construct_yaml_int(loader, node)
    text = str(node.value).lstrip("+-").replace("_", "").lower()
    return _HexInt(value) if text.startswith("0x") else value


_Loader.add_constructor("tag:yaml.org,2002:int", _construct_int)


def load(path: str) -> Spec:
    """Read and build the spec at `path` (a file path, reported in errors)."""
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except OSError as exc:
        raise SpecError(f"{path}: cannot read: {exc.strerror}") from None
    return loads(text, path)


def loads(text: str, source: str = "<spec>") -> Spec:
    try:
        raw = yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        raise SpecError(f"{source}: not valid YAML: {exc}") from None
    return build(raw, source)


def build(raw: Any, source: str = "<spec>") -> Spec:
    return _Builder(source).build(raw)


# --------------------------------------------------------------------------------------------
# Validation helpers


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v: Any) -> bool:
    return _is_int(v) or (isinstance(v, float) and math.isfinite(v))


def _f32_exact(v: float) -> bool:
    try:
        return bool(struct.unpack("<f", struct.pack("<f", v))[0] == v)
    except OverflowError:
        return False


class _Builder:
    def __init__(self, source: str) -> None:
        self.source = source
        self.named: dict[str, int] = {}

    def fail(self, where: str, why: str) -> SpecError:
        return SpecError(f"{self.source}: {where}: {why}" if where else f"{self.source}: {why}")

    def mapping(self, v: Any, where: str, required: set[str], optional: Collection[str] = ()) -> dict[str, Any]:
        if not isinstance(v, dict):
            raise self.fail(where, f"expected a mapping, got {type(v).__name__}")
        for k in v:
            if not isinstance(k, str):
                raise self.fail(where, f"key {k!r} is not a string (YAML reads yes/no/on/off as booleans: quote it)")
        missing = sorted(required - set(v))
        if missing:
            raise self.fail(where, f"missing key(s): {', '.join(missing)}")
        unknown = sorted(set(v) - required - set(optional))
        if unknown:
            raise self.fail(where, f"unknown key(s): {', '.join(unknown)}")
        return v

    def ident(self, name: Any, where: str, pattern: re.Pattern[str], what: str) -> str:
        if isinstance(name, bool):
            raise self.fail(where, f"{what} {name!r}: YAML reads yes/no/on/off as booleans: quote it")
        if not isinstance(name, str) or not pattern.match(name):
            kind = "lower_snake_case" if pattern is _LOWER else "UPPER_SNAKE_CASE"
            raise self.fail(where, f"{what} {name!r} is not a {kind} identifier")
        if name.endswith("_") or "__" in name:
            raise self.fail(where, f"{what} {name!r} must not end in or double an underscore")
        return name

    def doc(self, v: dict[str, Any], where: str) -> str:
        d = v.get("doc", "")
        if not isinstance(d, str):
            raise self.fail(where, "doc must be a string")
        if "*/" in d:
            raise self.fail(where, "doc must not contain '*/' (it ends a C comment)")
        return " ".join(d.split())

    # ----------------------------------------------------------------------------------------

    def build(self, raw: Any) -> Spec:
        top = self.mapping(raw, "", {"version", "messages", "links"},
                           {"constants", "parameters", "errors", "enums", "flags", "structs"})
        version = top["version"]
        if not _is_int(version) or not 1 <= version <= 0xFFFF:
            raise self.fail("version", "must be an integer in 1..65535")
        constants = self.constants(top.get("constants") or {})
        parameters = self.constants(top.get("parameters") or {}, "parameter")
        self.named = {c.name: c.value for c in constants}
        errors = self.errors(top.get("errors") or {})
        enums = self.enums(top.get("enums") or {})
        flags = self.flags(top.get("flags") or {}, enums)
        self.check_global_names(constants + parameters, enums, flags)
        structs = self.structs(top.get("structs") or {}, enums, flags)
        links = self.links(top["links"], structs, enums)
        messages = self.messages(top["messages"], links, structs, enums, flags)
        spec = Spec(self.source, version, constants, errors, enums, flags, links, structs, messages, parameters)
        spec.canonical = _spec_canonical(spec)
        spec.spec_hash = int.from_bytes(hashlib.sha256(spec.canonical.encode()).digest()[:4], "big")
        return spec

    def constants(self, raw: Any, kind: str = "constant") -> list[Constant]:
        if not isinstance(raw, dict):
            raise self.fail(f"{kind}s", "expected a mapping")
        out = []
        for name, v in raw.items():
            where = f"{kind} {name}"
            self.ident(name, where, _UPPER, f"{kind} name")
            v = self.mapping(v, where, {"value"}, {"doc"})
            value = v["value"]
            if not _is_int(value) or not -(1 << 63) <= value < (1 << 64):
                raise self.fail(where, "value must be an integer that fits 64 bits")
            out.append(Constant(name, int(value), self.doc(v, where), isinstance(value, _HexInt)))
        return out

    def errors(self, raw: Any) -> list[ErrorDef]:
        if not isinstance(raw, dict):
            raise self.fail("errors", "expected a mapping")
        out: list[ErrorDef] = []
        seen: dict[int, str] = {}
        for name, v in raw.items():
            where = f"error {name}"
            self.ident(name, where, _UPPER, "error name")
            v = self.mapping(v, where, {"value"}, {"doc"})
            value = v["value"]
            if not _is_int(value) or not -32768 <= value <= 0:
                raise self.fail(where, "value must be 0 (OK) or a negative integer >= -32768 (it travels as i16)")
            if (name == "OK") != (value == 0):
                raise self.fail(where, "OK must be the only error with value 0")
            if value in seen:
                raise self.fail(where, f"duplicate value {value} (also {seen[value]})")
            seen[value] = name
            out.append(ErrorDef(name, int(value), self.doc(v, where)))
        if out and "OK" not in {e.name for e in out}:
            raise self.fail("errors", "must define OK = 0")
        return out

    def enums(self, raw: Any) -> dict[str, EnumDef]:
        if not isinstance(raw, dict):
            raise self.fail("enums", "expected a mapping")
        out: dict[str, EnumDef] = {}
        for name, v in raw.items():
            where = f"enum {name}"
            self.ident(name, where, _LOWER, "enum name")
            v = self.mapping(v, where, {"values"}, {"doc"})
            vals = v["values"]
            if not isinstance(vals, dict) or not vals:
                raise self.fail(where, "values must be a non-empty mapping NAME: value")
            values: list[EnumValue] = []
            seen: dict[int, str] = {}
            for vn, vv in vals.items():
                self.ident(vn, where, _UPPER, "enum value name")
                # C requires enumerators to be representable as int.
                if not _is_int(vv) or not -(1 << 31) <= vv < (1 << 31):
                    raise self.fail(f"{where}.{vn}", "value must be an integer that fits a C int (32 bits)")
                if vv in seen:
                    raise self.fail(f"{where}.{vn}", f"duplicate value {vv} (also {seen[vv]})")
                seen[vv] = vn
                values.append(EnumValue(vn, int(vv), isinstance(vv, _HexInt)))
            out[name] = EnumDef(name, self.doc(v, where), values)
        return out

    def flags(self, raw: Any, enums: dict[str, EnumDef]) -> dict[str, FlagsDef]:
        if not isinstance(raw, dict):
            raise self.fail("flags", "expected a mapping")
        out: dict[str, FlagsDef] = {}
        for name, v in raw.items():
            where = f"flags {name}"
            self.ident(name, where, _LOWER, "flags name")
            if name in enums:
                raise self.fail(where, "an enum has the same name")
            v = self.mapping(v, where, {"bits"}, {"doc"})
            bits_raw = v["bits"]
            if not isinstance(bits_raw, dict) or not bits_raw:
                raise self.fail(where, "bits must be a non-empty mapping NAME: {value: ..}")
            bits: list[FlagBit] = []
            used = 0
            for bn, bv in bits_raw.items():
                bwhere = f"{where}.{bn}"
                self.ident(bn, bwhere, _UPPER, "flag name")
                if bn == "ALL":
                    raise self.fail(bwhere, "ALL is generated (the union of every bit)")
                bv = self.mapping(bv, bwhere, {"value"}, {"doc"})
                value = bv["value"]
                if not _is_int(value) or value <= 0 or value & (value - 1) or value >= (1 << 64):
                    raise self.fail(bwhere, "value must be a single bit (a power of two)")
                if used & value:
                    raise self.fail(bwhere, f"bit 0x{value:x} is used twice")
                used |= value
                bits.append(FlagBit(bn, int(value), self.doc(bv, bwhere)))
            out[name] = FlagsDef(name, self.doc(v, where), bits)
        return out

    def check_global_names(self, constants: list[Constant], enums: dict[str, EnumDef],
                           flags: dict[str, FlagsDef]) -> None:
        # Every one of these becomes a PROTO_<NAME> macro or enumerator in C.
        generated: dict[str, str] = {}
        for e in enums.values():
            for v in e.values:
                generated[f"{e.name.upper()}_{v.name}"] = f"enum {e.name}"
        for fl in flags.values():
            for b in fl.bits + [FlagBit("ALL", fl.mask, "")]:
                generated[f"{fl.name.upper()}_{b.name}"] = f"flags {fl.name}"
        seen: set[str] = set()
        for c in constants:
            if c.name in seen:
                raise self.fail(f"constant {c.name}", "duplicate constant or parameter name")
            seen.add(c.name)
            if c.name in generated:
                raise self.fail(f"constant {c.name}", f"PROTO_{c.name} would clash with {generated[c.name]}")

    # ----------------------------------------------------------------------------------------

    def structs(self, raw: Any, enums: dict[str, EnumDef], flags: dict[str, FlagsDef]) -> dict[str, StructDef]:
        if not isinstance(raw, dict):
            raise self.fail("structs", "expected a mapping")
        defs: dict[str, dict[str, Any]] = {}
        for name, v in raw.items():
            where = f"struct {name}"
            self.ident(name, where, _LOWER, "struct name")
            if name in SCALARS:
                raise self.fail(where, "a scalar type has that name")
            if name in enums or name in flags:
                raise self.fail(where, "an enum or flags set has that name")
            defs[name] = self.mapping(v, where, {"fields"}, {"doc"})
        out: dict[str, StructDef] = {}
        visiting: list[str] = []

        def resolve(name: str) -> StructDef:
            if name in out:
                return out[name]
            if name in visiting:
                raise self.fail(f"struct {name}", "contains itself (" + " -> ".join(visiting + [name]) + ")")
            visiting.append(name)
            v = defs[name]
            where = f"struct {name}"
            fields = self.field_list(v["fields"], where, lambda t: resolve(t) if t in defs else None,
                                     enums, flags, start=0)
            if not fields:
                raise self.fail(where, "has no fields")
            sd = StructDef(name, self.doc(v, where), fields, sum(f.size for f in fields))
            visiting.pop()
            out[name] = sd
            return sd

        for name in defs:
            resolve(name)
        return {name: out[name] for name in defs}  # spec order, not resolution order

    def field_list(self, raw: Any, where: str, struct_of: Any, enums: dict[str, EnumDef],
                   flags: dict[str, FlagsDef], start: int, reserved: frozenset[str] = frozenset()) -> list[Field]:
        if not isinstance(raw, list):
            raise self.fail(where, "fields must be a list")
        out: list[Field] = []
        offset = start
        names: set[str] = set()
        for i, fr in enumerate(raw):
            if not isinstance(fr, dict):
                raise self.fail(f"{where}, field #{i + 1}", "expected a mapping")
            fname = fr.get("name")
            fwhere = f"{where}, field {fname}" if isinstance(fname, str) else f"{where}, field #{i + 1}"
            fr = self.mapping(fr, fwhere, {"name", "type"}, {"doc", "count", "const", "min", "max", "enum", "flags"})
            fname = self.ident(fname, fwhere, _LOWER, "field name")
            if fname in names:
                raise self.fail(fwhere, "duplicate field name")
            if fname in reserved or fname in RESERVED_FIELD_NAMES or keyword.iskeyword(fname) \
                    or fname in C_KEYWORDS:
                raise self.fail(fwhere, "reserved name (used by the generated code, or a C/Python keyword)")
            names.add(fname)
            f = self.field(fr, fwhere, struct_of, enums, flags, offset)
            out.append(f)
            offset += f.size
        return out

    def field(self, fr: dict[str, Any], where: str, struct_of: Any, enums: dict[str, EnumDef],
              flags: dict[str, FlagsDef], offset: int, role: str = "field") -> Field:
        tname = fr["type"]
        if not isinstance(tname, str):
            raise self.fail(where, f"type {tname!r} is not a name")
        ftype: Scalar | StructDef | None = SCALARS.get(tname) or struct_of(tname)
        if ftype is None:
            raise self.fail(where, f"unknown type {tname!r} (scalars: {', '.join(SCALARS)}; or a struct)")
        fr = {k: self.named_value(v, f"{where}: {k}") if k in ("count", "min", "max") else v for k, v in fr.items()}
        count = fr.get("count")
        if count is not None and (not _is_int(count) or not 1 <= count <= 255):
            raise self.fail(where, "count must be an integer in 1..255")
        const, vmin, vmax = fr.get("const"), fr.get("min"), fr.get("max")
        enum = flag = None
        if "enum" in fr:
            enum = enums.get(fr["enum"]) if isinstance(fr["enum"], str) else None
            if enum is None:
                raise self.fail(where, f"unknown enum {fr['enum']!r}")
        if "flags" in fr:
            flag = flags.get(fr["flags"]) if isinstance(fr["flags"], str) else None
            if flag is None:
                raise self.fail(where, f"unknown flags {fr['flags']!r}")
        attrs = [k for k in ("const", "min", "max", "enum", "flags") if k in fr]
        if isinstance(ftype, StructDef) and attrs:
            raise self.fail(where, f"{'/'.join(attrs)} cannot apply to a struct field")
        if const is not None and len(attrs) > 1:
            raise self.fail(where, "const excludes min/max/enum/flags")
        if const is not None and count is not None:
            raise self.fail(where, "const arrays are not supported")
        if enum is not None and flag is not None:
            raise self.fail(where, "a field is an enum or a flags set, not both")
        if (enum is not None or flag is not None) and (vmin is not None or vmax is not None):
            raise self.fail(where, "min/max do not combine with enum/flags")
        f = Field(name=fr["name"], doc=self.doc(fr, where), role=role, type=ftype, count=count,
                  offset=offset, elem_size=ftype.size, const=None, min=vmin, max=vmax,
                  enum=enum, flags=flag)
        if isinstance(ftype, Scalar):
            self.scalar_bounds(f, ftype, where, const)
        return f

    def named_value(self, v: Any, where: str) -> Any:
        """count/min/max may name a constant (`count: MAX_ANCHORS`): its value."""
        if not isinstance(v, str):
            return v
        if v not in self.named:
            raise self.fail(where, f"{v!r} is not a number or the name of a constant")
        return self.named[v]

    def scalar_bounds(self, f: Field, t: Scalar, where: str, const: Any) -> None:
        if t.is_float and (f.enum or f.flags or const is not None):
            raise self.fail(where, f"{t.name} fields cannot be const, enum or flags")
        if const is not None:
            if not _is_int(const) or not t.lo <= const <= t.hi:
                raise self.fail(where, f"const {const!r} does not fit {t.name} ({t.lo}..{t.hi})")
            f.const = int(const)
            f.lo = f.hi = f.default = f.const
            return
        for key, v in (("min", f.min), ("max", f.max)):
            if v is None:
                continue
            if t.is_int and not _is_int(v):
                raise self.fail(where, f"{key} {v!r} is not an integer")
            if t.is_float and not _is_number(v):
                raise self.fail(where, f"{key} {v!r} is not a finite number")
            if not t.lo <= v <= t.hi:
                raise self.fail(where, f"{key} {v!r} does not fit {t.name} ({t.lo}..{t.hi})")
            if t.name == "f32" and not _f32_exact(float(v)):
                raise self.fail(where, f"{key} {v!r} is not exactly representable as f32")
        if f.min is not None and f.max is not None and f.min > f.max:
            raise self.fail(where, f"min {f.min} > max {f.max}")
        if t.is_float:
            f.min = None if f.min is None else float(f.min)
            f.max = None if f.max is None else float(f.max)
        f.check_min = f.min if f.min is not None and f.min > t.lo else None
        f.check_max = f.max if f.max is not None and f.max < t.hi else None
        # Floats: a declared bound also refuses NaN, so keep it even at the type's limit.
        if t.is_float:
            f.check_min, f.check_max = f.min, f.max
        f.lo = f.min if f.min is not None else t.lo
        f.hi = f.max if f.max is not None else t.hi
        if f.enum is not None:
            bad = [v.name for v in f.enum.values if not t.lo <= v.value <= t.hi]
            if bad:
                raise self.fail(where, f"enum {f.enum.name} value(s) {', '.join(bad)} do not fit {t.name}")
            f.lo, f.hi = f.enum.lo, f.enum.hi
            members = {v.value for v in f.enum.values}
            f.default = 0 if 0 in members else min(members)
            return
        if f.flags is not None:
            if t.is_float or f.flags.mask > t.hi:
                raise self.fail(where, f"flags {f.flags.name} do not fit {t.name}")
            f.lo, f.hi, f.default = 0, f.flags.mask, 0
            return
        zero = 0.0 if t.is_float else 0
        f.default = min(max(zero, f.lo), f.hi)

    # ----------------------------------------------------------------------------------------

    def links(self, raw: Any, structs: dict[str, StructDef], enums: dict[str, EnumDef]) -> dict[str, Link]:
        if not isinstance(raw, dict) or not raw:
            raise self.fail("links", "expected a non-empty mapping")
        out: dict[str, Link] = {}
        disc_enums: dict[str, str] = {}
        for name, v in raw.items():
            where = f"link {name}"
            self.ident(name, where, _LOWER, "link name")
            v = self.mapping(v, where, {"max_size", "discriminator"}, {"doc", "header", "trailer"})
            max_size = v["max_size"]
            if not _is_int(max_size) or not 1 <= max_size <= 65535:
                raise self.fail(where, "max_size must be an integer in 1..65535")
            header = None
            if "header" in v:
                header = structs.get(v["header"]) if isinstance(v["header"], str) else None
                if header is None:
                    raise self.fail(where, f"unknown header struct {v['header']!r}")
            d = self.mapping(v["discriminator"], f"{where}, discriminator", {"name", "type", "enum"})
            self.ident(d["name"], f"{where}, discriminator", _LOWER, "discriminator name")
            if d["type"] != "u8":
                raise self.fail(f"{where}, discriminator", f"type must be u8 (got {d['type']!r})")
            denum = enums.get(d["enum"]) if isinstance(d["enum"], str) else None
            if denum is None:
                raise self.fail(f"{where}, discriminator", f"unknown enum {d['enum']!r}")
            if denum.lo < 0 or denum.hi > 0xFF:
                raise self.fail(f"{where}, discriminator", f"enum {denum.name} has values outside u8")
            if denum.name in disc_enums:
                raise self.fail(f"{where}, discriminator", f"enum {denum.name} already types link {disc_enums[denum.name]}")
            disc_enums[denum.name] = name
            trailer = None
            if "trailer" in v:
                t = self.mapping(v["trailer"], f"{where}, trailer", {"name", "size", "crc"}, {"doc"})
                if not _is_int(t["size"]) or t["size"] != 2:
                    raise self.fail(f"{where}, trailer", "size must be 2 (a CRC-16)")
                if t["crc"] not in TRAILER_CRCS:
                    raise self.fail(f"{where}, trailer", f"crc must be one of {', '.join(TRAILER_CRCS)}")
                trailer = Trailer(self.ident(t["name"], f"{where}, trailer", _LOWER, "trailer name"),
                                  t["size"], t["crc"], self.doc(t, f"{where}, trailer"))
            link = Link(name, self.doc(v, where), max_size, header, d["name"], SCALARS["u8"], denum, trailer)
            if link.type_offset + 1 > max_size:
                raise self.fail(where, f"header and type byte ({link.type_offset + 1} bytes) exceed max_size {max_size}")
            out[name] = link
        return out

    def messages(self, raw: Any, links: dict[str, Link], structs: dict[str, StructDef],
                 enums: dict[str, EnumDef], flags: dict[str, FlagsDef]) -> list[Message]:
        if not isinstance(raw, list) or not raw:
            raise self.fail("messages", "expected a non-empty list")
        out: list[Message] = []
        names: dict[str, str] = {s: "a struct" for s in structs}
        classes: dict[str, str] = {camel(s): s for s in structs}
        for i, mr in enumerate(raw):
            if not isinstance(mr, dict):
                raise self.fail(f"message #{i + 1}", "expected a mapping")
            mname = mr.get("name")
            where = f"message {mname}" if isinstance(mname, str) else f"message #{i + 1}"
            mr = self.mapping(mr, where, {"name", "link", "id", "fields"}, {"doc"})
            mname = self.ident(mname, where, _LOWER, "message name")
            if mname in names:
                raise self.fail(where, f"duplicate name (already {names[mname]})")
            names[mname] = "a message"
            link = links.get(mr["link"]) if isinstance(mr["link"], str) else None
            if link is None:
                raise self.fail(where, f"unknown link {mr['link']!r}")
            if not mname.startswith(link.name + "_"):
                raise self.fail(where, f"name must start with its link's name ({link.name}_...)")
            cls = camel(mname)
            if cls in classes:
                raise self.fail(where, f"class name {cls} clashes with {classes[cls]}")
            classes[cls] = mname
            ev = self.message_id(mr["id"], link, where)
            clash = next((m for m in link.messages if m.id == ev.value), None)
            if clash is not None:
                raise self.fail(where, f"duplicate id {ev.name} (= {ev.value}) on link {link.name}, also {clash.name}")
            slots: list[Field] = []
            if link.header is not None:
                slots.append(Field("hdr", link.header.doc, "header", link.header, None, 0, link.header.size,
                                   None, None, None, None, None))
            disc = Field(link.disc_name, "message type", "discriminator", link.disc_type, None,
                         link.type_offset, 1, ev.value, None, None, link.disc_enum, None)
            disc.lo = disc.hi = disc.default = ev.value
            slots.append(disc)
            reserved = frozenset({link.disc_name})
            slots += self.field_list(mr["fields"], where, lambda t: structs.get(t), enums, flags,
                                     start=link.type_offset + 1, reserved=reserved)
            msg = Message(mname, self.doc(mr, where), link, ev.name, ev.value, slots)
            msg.size = sum(s.size for s in slots)
            if msg.size > link.max_size:
                raise self.fail(where, f"encodes to {msg.size} bytes, more than link {link.name}'s max_size {link.max_size}")
            msg.canonical = _message_canonical(msg)
            digest = hashlib.sha256(msg.canonical.encode()).digest()
            msg.fingerprint = int.from_bytes(digest[:4], "big")
            msg.crc_extra = digest[0] ^ digest[1] ^ digest[2] ^ digest[3]
            link.messages.append(msg)
            out.append(msg)
        return out

    def message_id(self, raw_id: Any, link: Link, where: str) -> EnumValue:
        enum = link.disc_enum
        if isinstance(raw_id, str):
            ev = enum.by_name(raw_id)
        elif _is_int(raw_id):
            ev = next((v for v in enum.values if v.value == raw_id), None)
        else:
            ev = None
        if ev is None:
            raise self.fail(where, f"id {raw_id!r} is not a member of enum {enum.name} (link {link.name})")
        return ev


# --------------------------------------------------------------------------------------------
# Canonical texts: what a fingerprint / the spec hash covers. Docs are left out on purpose, so
# rewording a comment keeps two builds compatible; so are the engine parameters, which tune
# behaviour without changing a byte on any link.


def _layout(fields: list[Field]) -> str:
    parts = []
    for f in fields:
        if f.role == "discriminator":
            parts.append(f"{f.name}:{f.scalar.name}")  # the id itself travels in the type byte
            continue
        t = f"{f.struct.name}{{{_layout(f.struct.fields)}}}" if f.is_struct else f.scalar.name
        s = f"{f.name}:{t}"
        if f.count:
            s += f"[{f.count}]"
        if f.const is not None:
            s += f"={f.const}"
        parts.append(s)
    return ";".join(parts)


def _message_canonical(m: Message) -> str:
    return f"uwbloc-message/1 {m.name} {_layout(m.slots)}"


def _checks(f: Field) -> dict[str, Any]:
    d: dict[str, Any] = {"name": f.name, "type": f.type.name, "count": f.count, "const": f.const,
                         "min": f.min, "max": f.max,
                         "enum": f.enum.name if f.enum else None, "flags": f.flags.name if f.flags else None}
    return {k: v for k, v in d.items() if v is not None}


def _spec_canonical(s: Spec) -> str:
    obj = {
        "version": s.version,
        "constants": [[c.name, c.value] for c in s.constants],
        "errors": [[e.name, e.value] for e in s.errors],
        "enums": {e.name: [[v.name, v.value] for v in e.values] for e in s.enums.values()},
        "flags": {f.name: [[b.name, b.value] for b in f.bits] for f in s.flags.values()},
        "structs": {st.name: [_checks(f) for f in st.fields] for st in s.structs.values()},
        "links": {
            ln.name: {"max_size": ln.max_size, "header": ln.header.name if ln.header else None,
                      "disc": [ln.disc_name, ln.disc_type.name, ln.disc_enum.name],
                      "trailer": [ln.trailer.name, ln.trailer.size, ln.trailer.crc] if ln.trailer else None}
            for ln in s.links.values()
        },
        "messages": [[m.name, m.link.name, m.id, m.canonical, [_checks(f) for f in m.fields]] for m in s.messages],
    }
    return json.dumps(obj, separators=(",", ":"), sort_keys=False)
