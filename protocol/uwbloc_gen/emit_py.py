"""Python module host/uwbloc/protocol/generated.py: compiled construct Structs for the bytes,
frozen dataclasses for the API, and validation so that bad input only ever raises
ProtocolError (with the same ErrorCode the C decoders return for the same bytes)."""
from __future__ import annotations

from . import BANNER
from .model import Field, Message, Spec, StructDef, camel

CONSTRUCT = {"u8": "Int8ul", "i8": "Int8sl", "u16": "Int16ul", "i16": "Int16sl", "u32": "Int32ul",
             "i32": "Int32sl", "u64": "Int64ul", "i64": "Int64sl", "f32": "Float32l", "f64": "Float64l"}

RUNTIME = '''
class ProtocolError(ValueError):
    """Bad bytes or bad field values; the only exception encode/decode raise for bad input.
    `code` is the ErrorCode a C decoder returns for the same input."""

    def __init__(self, code: ErrorCode, message: str) -> None:
        super().__init__(f"{message} [{code.name}]")
        self.code = code


def _as_bytes(data: object, what: str) -> bytes:
    if isinstance(data, bytes):
        return data
    if isinstance(data, (bytearray, memoryview)):
        return bytes(data)
    raise ProtocolError(ErrorCode.ARG, f"{what}: expected bytes, got {type(data).__name__}")


def _frame(data: object, cls: Any) -> bytes:
    """Length and type checks, in the C decoders' order: SHORT, TYPE, SHORT/LONG."""
    if type(data) is not bytes:
        data = _as_bytes(data, cls.__name__)
    n = len(data)
    t = cls.TYPE_OFFSET
    if n <= t:
        raise ProtocolError(ErrorCode.SHORT, f"{cls.__name__}: {n} bytes, needs {cls.SIZE}")
    if data[t] != cls.ID:
        raise ProtocolError(ErrorCode.TYPE, f"{cls.__name__}: type byte 0x{data[t]:02x}, expected 0x{cls.ID:02x}")
    if n != cls.SIZE:
        code = ErrorCode.SHORT if n < cls.SIZE else ErrorCode.LONG
        raise ProtocolError(code, f"{cls.__name__}: {n} bytes, needs {cls.SIZE}")
    return data


def _range_error(what: str, value: object, rule: str) -> ProtocolError:
    return ProtocolError(ErrorCode.RANGE, f"{what} = {value!r}: {rule}")


# Encoding: accept what the field can hold, refuse everything else with ProtocolError.

def _int(v: object, lo: int, hi: int, what: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int):  # bool is an int, but never a field value
        raise ProtocolError(ErrorCode.ARG, f"{what}: expected int, got {type(v).__name__}")
    n = int(v)  # IntEnum/IntFlag members become plain ints
    if not lo <= n <= hi:
        raise _range_error(what, n, f"outside {lo}..{hi}")
    return n


def _enum(v: object, members: frozenset[int], enum: str, what: str) -> int:
    n = _int(v, -(1 << 63), (1 << 64) - 1, what)
    if n not in members:
        raise _range_error(what, n, f"not a member of {enum}")
    return n


def _flags(v: object, mask: int, flags: str, what: str) -> int:
    n = _int(v, 0, (1 << 64) - 1, what)
    if n & ~mask:
        raise _range_error(what, n, f"bits outside {flags} (0x{mask:x})")
    return n


def _float(v: object, lo: float | None, hi: float | None, packer: _struct.Struct, what: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ProtocolError(ErrorCode.ARG, f"{what}: expected float, got {type(v).__name__}")
    try:
        x = float(v)
        packer.pack(x)  # refuses finite values the format cannot hold
    except (OverflowError, _struct.error):
        raise _range_error(what, v, "does not fit the float format") from None
    # Written so that NaN fails a declared bound, as in C.
    if (lo is not None and not x >= lo) or (hi is not None and not x <= hi):
        raise _range_error(what, v, f"outside {lo}..{hi}")
    return x


def _seq(v: Any, n: int, what: str) -> Sequence[Any]:
    if not isinstance(v, (tuple, list)):
        raise ProtocolError(ErrorCode.ARG, f"{what}: expected a tuple of {n}, got {type(v).__name__}")
    if len(v) != n:
        raise ProtocolError(ErrorCode.ARG, f"{what}: expected {n} items, got {len(v)}")
    return v


def _obj(v: Any, cls: Any, what: str) -> Any:
    if not isinstance(v, cls):
        raise ProtocolError(ErrorCode.ARG, f"{what}: expected {cls.__name__}, got {type(v).__name__}")
    return v


def _build(cs: Any, obj: dict[str, Any], what: str) -> bytes:
    try:
        return bytes(cs.build(obj))
    except (ConstructError, _struct.error, OverflowError, TypeError, ValueError) as exc:
        raise ProtocolError(ErrorCode.RANGE, f"{what}: {exc}") from None


def _parse(cs: Any, data: bytes, what: str) -> Any:
    try:
        return cs.parse(data)
    except ConstructError as exc:  # unreachable after _frame(); kept so nothing else escapes
        raise ProtocolError(ErrorCode.SHORT, f"{what}: {exc}") from None


# Decoding: construct has produced ints/floats of the right width; check the spec's rules.

def _dec_range(v: Any, lo: Any, hi: Any, what: str) -> Any:
    if not (v >= lo and v <= hi):  # NaN fails
        raise _range_error(what, v, f"outside {lo}..{hi}")
    return v


def _dec_min(v: Any, lo: Any, what: str) -> Any:
    if not v >= lo:
        raise _range_error(what, v, f"below {lo}")
    return v


def _dec_max(v: Any, hi: Any, what: str) -> Any:
    if not v <= hi:
        raise _range_error(what, v, f"above {hi}")
    return v


def _dec_enum(v: int, by_value: dict[int, Any], enum: str, what: str) -> Any:
    e = by_value.get(v)
    if e is None:
        raise _range_error(what, v, f"not a member of {enum}")
    return e


def _dec_flags(v: int, cls: Any, mask: int, cache: dict[int, Any], what: str) -> Any:
    f = cache.get(v)
    if f is None:
        if v & ~mask:
            raise _range_error(what, v, f"bits outside {cls.__name__} (0x{mask:x})")
        f = cache[v] = cls(v)
    return f


def _dec_const(v: int, const: int, what: str) -> None:
    if v != const:
        raise _range_error(what, v, f"must be 0x{const:x}")
'''


def _doc_line(text: str) -> str:
    return f"  # {text}" if text else ""


def py_num(v: float | int) -> str:
    return repr(v)


# --------------------------------------------------------------------------------------------


def cs_name(name: str) -> str:
    """The module-level construct Struct of a struct or message."""
    return f"_CS_{name.upper()}"


def annotation(f: Field) -> str:
    if f.is_struct:
        base = camel(f.struct.name)
    elif f.enum is not None:
        base = camel(f.enum.name)
    elif f.flags is not None:
        base = camel(f.flags.name)
    else:
        base = "float" if f.scalar.is_float else "int"
    return f"tuple[{base}, ...]" if f.count else base


def default(f: Field) -> str:
    if f.is_struct:
        one = f"{camel(f.struct.name)}()"
    elif f.enum is not None:
        one = f"{camel(f.enum.name)}.{next(v.name for v in f.enum.values if v.value == f.default)}"
    elif f.flags is not None:
        one = f"{camel(f.flags.name)}(0)"
    else:
        one = py_num(f.default)
    return f"({one},) * {f.count}" if f.count else one


def encode_expr(f: Field, v: str, what: str) -> str:
    """Validated value of `v` for construct's build, for one element of field `f`."""
    if f.is_struct:
        return f"_obj({v}, {camel(f.struct.name)}, {what})._to_c({what})"
    t = f.scalar
    if f.enum is not None:
        return f"_enum({v}, _{f.enum.name.upper()}_VALUES, {camel(f.enum.name)!r}, {what})"
    if f.flags is not None:
        return f"_flags({v}, 0x{f.flags.mask:x}, {camel(f.flags.name)!r}, {what})"
    if t.is_float:
        lo = py_num(f.check_min) if f.check_min is not None else "None"
        hi = py_num(f.check_max) if f.check_max is not None else "None"
        return f"_float({v}, {lo}, {hi}, _PACK_{t.name.upper()}, {what})"
    return f"_int({v}, {f.lo}, {f.hi}, {what})"


def decode_expr(f: Field, v: str, what: str) -> str:
    if f.is_struct:
        return f"{camel(f.struct.name)}._from_c({v})"
    if f.enum is not None:
        return f"_dec_enum({v}, _{f.enum.name.upper()}_BY_VALUE, {camel(f.enum.name)!r}, {what!r})"
    if f.flags is not None:
        fl = f.flags
        return f"_dec_flags({v}, {camel(fl.name)}, 0x{fl.mask:x}, _{fl.name.upper()}_CACHE, {what!r})"
    if f.check_min is not None and f.check_max is not None:
        return f"_dec_range({v}, {py_num(f.check_min)}, {py_num(f.check_max)}, {what!r})"
    if f.check_min is not None:
        return f"_dec_min({v}, {py_num(f.check_min)}, {what!r})"
    if f.check_max is not None:
        return f"_dec_max({v}, {py_num(f.check_max)}, {what!r})"
    return v


def to_c_lines(slots: list[Field], cls: str) -> list[str]:
    """Body of `_to_c(self, where)`: a dict for construct's build, every field validated."""
    L = ["        return {"]
    for f in slots:
        if f.const is not None:
            L.append(f"            {f.name!r}: {f.const},")
        elif f.count:
            item = encode_expr(f, "v", f'f"{{where}}.{f.name}[{{i}}]"')
            L.append(f"            {f.name!r}: [{item}")
            L.append(f"                for i, v in enumerate(_seq(self.{f.name}, {f.count}, where + {'.' + f.name!r}))],")
        else:
            L.append(f"            {f.name!r}: {encode_expr(f, 'self.' + f.name, 'where + ' + repr('.' + f.name))},")
    L.append("        }")
    return L


def from_c_lines(slots: list[Field], cls: str) -> list[str]:
    """Body of `_from_c(cls, c)`: check constants and ranges, build the dataclass."""
    L: list[str] = []
    for f in slots:
        if f.const is not None and f.role != "discriminator":
            L.append(f"        _dec_const(c[{f.name!r}], 0x{f.const:x}, {cls + '.' + f.name!r})")
    args = []
    for f in slots:
        if not f.is_member or f.role == "discriminator":
            continue
        what = f"{cls}.{f.name}"
        if f.count:
            item = decode_expr(f, "v", what)
            args.append(f"tuple(c[{f.name!r}])" if item == "v"
                        else f"tuple([{item} for v in c[{f.name!r}]])")
        else:
            args.append(decode_expr(f, f"c[{f.name!r}]", what))
    one_line = f"        return cls({', '.join(args)})"
    if len(one_line) <= 100:
        L.append(one_line)
    else:
        L += ["        return cls("] + [f"            {a}," for a in args] + ["        )"]
    return L


def construct_def(name: str, slots: list[Field], compiled: bool) -> str:
    parts = []
    for f in slots:
        sub = cs_name(f.struct.name) if f.is_struct else CONSTRUCT[f.scalar.name]
        if f.count:
            sub = f"Array({f.count}, {sub})"
        parts.append(f"    {f.name!r} / {sub},")
    body = "\n".join(parts)
    return f"{cs_name(name)} = Struct(\n{body}\n){'.compile()' if compiled else ''}"


def dataclass_fields(members: list[Field]) -> list[str]:
    return [f"    {f.name}: {annotation(f)} = {default(f)}{_doc_line(f.doc)}" for f in members]


def struct_class(st: StructDef) -> list[str]:
    cls = camel(st.name)
    L = [construct_def(st.name, st.fields, compiled=False), "", "",
         "@dataclass(frozen=True, slots=True)", f"class {cls}:",
         f'    """{st.doc or st.name} ({st.size} bytes)."""', ""]
    L += dataclass_fields(st.members)
    L += ["", f"    SIZE: ClassVar[int] = {st.size}", f"    NAME: ClassVar[str] = {st.name!r}", "",
          "    def _to_c(self, where: str) -> dict[str, Any]:"]
    L += to_c_lines(st.fields, cls)
    L += ["", "    @classmethod", f"    def _from_c(cls, c: Any) -> {cls}:"]
    L += from_c_lines(st.fields, cls)
    return L


def message_class(m: Message) -> list[str]:
    cls = m.class_name
    L = [construct_def(m.name, m.slots, compiled=True), "", "",
         "@dataclass(frozen=True, slots=True)", f"class {cls}:",
         f'    """{m.doc or m.name} ({m.size} byte{"s" if m.size != 1 else ""} on link {m.link.name})."""', ""]
    L += dataclass_fields(m.members)
    L += ([""] if m.members else []) + [
          f"    ID: ClassVar[int] = 0x{m.id:02x}  # {camel(m.link.disc_enum.name)}.{m.id_name}",
          f"    SIZE: ClassVar[int] = {m.size}",
          f"    FINGERPRINT: ClassVar[int] = 0x{m.fingerprint:08x}",
          f"    CRC_EXTRA: ClassVar[int] = 0x{m.crc_extra:02x}",
          f"    LINK: ClassVar[str] = {m.link.name!r}",
          f"    NAME: ClassVar[str] = {m.name!r}",
          f"    TYPE_OFFSET: ClassVar[int] = {m.type_offset}",
          f"    OFFSETS: ClassVar[dict[str, int]] = {{{', '.join(f'{f.name!r}: {f.offset}' for f in m.fields)}}}",
          "",
          "    def encode(self) -> bytes:",
          f"        return _build({cs_name(m.name)}, self._to_c({cls!r}), {cls!r})",
          "",
          "    @classmethod",
          f"    def decode(cls, data: bytes) -> {cls}:",
          f"        return cls._from_c(_parse({cs_name(m.name)}, _frame(data, cls), {cls!r}))",
          "",
          "    def _to_c(self, where: str) -> dict[str, Any]:"]
    L += to_c_lines(m.slots, cls)
    L += ["", "    @classmethod", f"    def _from_c(cls, c: Any) -> {cls}:"]
    L += from_c_lines(m.slots, cls)
    return L


def used_scalars(spec: Spec) -> set[str]:
    """Scalar types on the wire, so the module imports no construct class it does not use."""
    fields = [f for st in spec.structs.values() for f in st.fields] + [f for m in spec.messages for f in m.slots]
    return {f.scalar.name for f in fields if not f.is_struct}


def emit(spec: Spec) -> dict[str, str]:
    L = [f"# {BANNER}",
         f'"""uwbloc wire protocol version {spec.version}: constants, enums and one frozen dataclass per',
         "message, with encode()/decode() over compiled construct Structs. Every bad input raises",
         'ProtocolError, whose .code matches the C decoders\' return value for the same bytes."""',
         "from __future__ import annotations", "",
         "import struct as _struct",
         "from dataclasses import dataclass",
         "from enum import IntEnum, IntFlag",
         "from typing import Any, ClassVar, Sequence, Union", "",
         "from construct import (", "    Array,", "    ConstructError,",
         *[f"    {n}," for n in sorted({CONSTRUCT[t] for t in used_scalars(spec)})], "    Struct,", ")",
         "", f"PROTO_VERSION = {spec.version}", f"SPEC_HASH = 0x{spec.spec_hash:08x}", ""]
    for c in spec.constants:
        L.append(f"{c.name} = {f'0x{c.value:X}' if c.hex and c.value >= 0 else c.value}{_doc_line(c.doc)}")
    if spec.parameters:
        L += ["", "# Engine parameters: the one table of timeouts, gaps and tries shared by the firmware images,",
              "# the simulator and replay (PROTO_PARAM_* in C; not part of SPEC_HASH)."]
        L += [f"PARAM_{c.name} = {c.value}{_doc_line(c.doc)}" for c in spec.parameters]
        L += ["PARAMETERS: dict[str, int] = {"] + [f"    {c.name!r}: PARAM_{c.name}," for c in spec.parameters] + ["}"]
    L += ["", "", "class ErrorCode(IntEnum):", '    """Error codes shared with the C core (negative return values)."""', ""]
    L += [f"    {e.name} = {e.value}{_doc_line(e.doc)}" for e in spec.errors]
    L += ["", RUNTIME.strip("\n"), ""]
    for e in spec.enums.values():
        L += ["", f"class {camel(e.name)}(IntEnum):", f'    """{e.doc or e.name}"""', ""]
        L += [f"    {v.name} = {f'0x{v.value:02X}' if v.hex and v.value >= 0 else v.value}" for v in e.values]
        L += ["", "", f"_{e.name.upper()}_VALUES = frozenset(int(v) for v in {camel(e.name)})",
              f"_{e.name.upper()}_BY_VALUE = {{int(v): v for v in {camel(e.name)}}}", ""]
    for fl in spec.flags.values():
        L += ["", f"class {camel(fl.name)}(IntFlag):", f'    """{fl.doc or fl.name}"""', ""]
        L += [f"    {b.name} = 0x{b.value:02x}{_doc_line(b.doc)}" for b in fl.bits]
        L += ["", "", f"{fl.name.upper()}_ALL = 0x{fl.mask:02x}",
              f"_{fl.name.upper()}_CACHE: dict[int, {camel(fl.name)}] = {{}}", ""]
    L += ["", "@dataclass(frozen=True)", "class LinkInfo:", "    name: str", "    max_size: int",
          "    header_size: int", "    type_offset: int", "    largest_size: int", "    trailer_size: int",
          "    trailer_crc: str | None", "", ""]
    L.append("LINKS: dict[str, LinkInfo] = {")
    for ln in spec.links.values():
        tr = ln.trailer
        L.append(f"    {ln.name!r}: LinkInfo({ln.name!r}, {ln.max_size}, {ln.type_offset}, {ln.type_offset}, "
                 f"{ln.largest_message}, {tr.size if tr else 0}, {tr.crc if tr else None!r}),")
    L += ["}", "", "_PACK_F32 = _struct.Struct('<f')", "_PACK_F64 = _struct.Struct('<d')", ""]
    for st in spec.structs.values():
        L += ["", *struct_class(st), ""]
    for m in spec.messages:
        L += ["", *message_class(m), ""]
    L.append("")
    for ln in spec.links.values():
        names = [m.class_name for m in ln.messages]
        L.append(f"{camel(ln.name)}Message = Union[{', '.join(names)}]")
    L += ["", "MESSAGES: dict[str, dict[int, type]] = {"]
    for ln in spec.links.values():
        L.append(f"    {ln.name!r}: {{" + ", ".join(f"0x{m.id:02x}: {m.class_name}" for m in ln.messages) + "},")
    L += ["}", ""]
    for ln in spec.links.values():
        L += ["", f"def decode_{ln.name}(data: bytes) -> {camel(ln.name)}Message:",
              f'    """Decode one {ln.name} message, whichever its type byte names."""',
              f"    data = _as_bytes(data, {ln.name + ' message'!r})",
              f"    if len(data) < {ln.min_frame}:",
              f"        raise ProtocolError(ErrorCode.SHORT, f\"{ln.name} message: {{len(data)}} bytes, no type byte\")",
              f"    cls: Any = MESSAGES[{ln.name!r}].get(data[{ln.type_offset}])",
              "    if cls is None:",
              f"        raise ProtocolError(ErrorCode.TYPE, f\"{ln.name} message: unknown type 0x{{data[{ln.type_offset}]:02x}}\")",
              "    return cls.decode(data)  # type: ignore[no-any-return]", ""]
    public = (["PROTO_VERSION", "SPEC_HASH"] + [c.name for c in spec.constants]
              + [f"PARAM_{c.name}" for c in spec.parameters] + (["PARAMETERS"] if spec.parameters else [])
              + ["ErrorCode", "ProtocolError"]
              + [camel(e.name) for e in spec.enums.values()]
              + [n for fl in spec.flags.values() for n in (camel(fl.name), f"{fl.name.upper()}_ALL")]
              + ["LinkInfo", "LINKS"] + [camel(st.name) for st in spec.structs.values()]
              + [m.class_name for m in spec.messages]
              + [f"{camel(ln.name)}Message" for ln in spec.links.values()] + ["MESSAGES"]
              + [f"decode_{ln.name}" for ln in spec.links.values()])
    L += ["", "__all__ = ["] + [f"    {n!r}," for n in public] + ["]"]
    return {"host/uwbloc/protocol/generated.py": "\n".join(L).rstrip() + "\n"}
