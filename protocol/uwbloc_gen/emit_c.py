"""C11 headers: proto_common.h (constants, errors, enums, flags, byte helpers, shared structs)
and one proto_<link>.h per link. Only `static inline` functions, enums and #defines, so the
headers add no symbols, no globals and no heap to a firmware image."""
from __future__ import annotations

from . import BANNER
from .model import Field, Link, Message, Scalar, Spec, StructDef

C_TYPES = {"u8": "uint8_t", "i8": "int8_t", "u16": "uint16_t", "i16": "int16_t", "u32": "uint32_t",
           "i32": "int32_t", "u64": "uint64_t", "i64": "int64_t", "f32": "float", "f64": "double"}


# --------------------------------------------------------------------------------------------
# Literals and names


def int_literal(value: int, t: Scalar | None = None, hex_: bool = False) -> str:
    """A literal of the right type so comparisons stay free of -Wsign-compare/-Wconversion:
    plain int for types narrower than int, u/ULL for unsigned 32/64-bit, LL beyond int."""
    digits = f"0x{value:X}" if hex_ and value >= 0 else str(value)
    wide_unsigned = t is not None and not t.signed and t.size >= 4
    if value < 0:
        if value >= -(1 << 31):
            return f"({value + 1} - 1)" if value == -(1 << 31) else str(value)
        if value == -(1 << 63):
            return "(-9223372036854775807LL - 1)"
        return f"{value}LL"
    if value <= 0x7FFFFFFF and not wide_unsigned:
        return digits
    if value <= 0xFFFFFFFF:
        return digits + "u"
    return digits + "ULL"


def float_literal(value: float, t: Scalar) -> str:
    text = repr(float(value))
    if "e" not in text and "." not in text:
        text += ".0"
    return text + ("f" if t.name == "f32" else "")


def mask_literal(value: int) -> str:
    width = 2 if value <= 0xFF else 4 if value <= 0xFFFF else 8 if value <= 0xFFFFFFFF else 16
    return f"0x{value:0{width}x}" + ("u" if value <= 0xFFFFFFFF else "ULL")


def constant_literal(value: int, hex_: bool) -> str:
    return int_literal(value, None, hex_)


def param_literal(value: int) -> str:
    """Parameters are counts and durations, compared with unsigned fields: unsigned literals."""
    if value < 0:
        raise ValueError("engine parameters are not negative")
    return f"{value}u" if value <= 0xFFFFFFFF else f"{value}ULL"


def macro(*parts: str) -> str:
    return "_".join(p.upper() for p in ("proto",) + parts)


def plural(n: int, unit: str) -> str:
    return f"{n} {unit}" + ("" if n == 1 else "s")


def comment(text: str) -> str:
    return f" /* {text} */" if text else ""


# --------------------------------------------------------------------------------------------
# Field code


def member_decl(f: Field) -> str:
    ctype = f"struct proto_{f.struct.name}" if f.is_struct else C_TYPES[f.scalar.name]
    dim = f"[{f.count}]" if f.count else ""
    return f"\t{ctype} {f.name}{dim};{comment(f.doc)}"


def invalid_condition(f: Field, v: str) -> str | None:
    """A C expression true when the value `v` of field `f` is out of its range (None: the
    type cannot hold an invalid value)."""
    if f.is_struct:
        return f"proto_{f.struct.name}_check(&{v}) != UWBLOC_OK" if f.struct.has_member_check else None
    t = f.scalar
    if f.enum is not None:
        return f"!proto_{f.enum.name}_is_valid((int64_t){v})"
    if f.flags is not None:
        return f"((uint64_t){v} & ~(uint64_t){macro(f.flags.name, 'ALL')}) != 0u"
    if t.is_float:
        terms = []
        if f.check_min is not None:
            terms.append(f"{v} >= {float_literal(f.check_min, t)}")
        if f.check_max is not None:
            terms.append(f"{v} <= {float_literal(f.check_max, t)}")
        # Written as !(in range) so NaN, which compares false, is refused too.
        return f"!({' && '.join(terms)})" if terms else None
    terms = []
    if f.check_min is not None:
        terms.append(f"{v} < {int_literal(int(f.check_min), t)}")
    if f.check_max is not None:
        terms.append(f"{v} > {int_literal(int(f.check_max), t)}")
    return " || ".join(terms) if terms else None


def check_lines(fields: list[Field], obj: str) -> list[str]:
    out: list[str] = []
    for f in fields:
        if not f.is_member:
            continue
        if f.count:
            cond = invalid_condition(f, f"{obj}->{f.name}[i]")
            if cond:
                out += [f"\tfor (size_t i = 0; i < {f.count}; i++)",
                        f"\t\tif ({cond})", "\t\t\treturn UWBLOC_ERR_RANGE;"]
        else:
            cond = invalid_condition(f, f"{obj}->{f.name}")
            if cond:
                out += [f"\tif ({cond})", "\t\treturn UWBLOC_ERR_RANGE;"]
    return out


def at(f: Field, index: str | None) -> str:
    if index is None:
        return f"p + {f.offset}"
    step = "i" if f.elem_size == 1 else f"i * {f.elem_size}"
    return f"p + {f.offset} + {step}"


def put_lines(fields: list[Field], obj: str) -> list[str]:
    out: list[str] = []
    for f in fields:
        if f.const is not None:
            lit = int_literal(f.const, f.scalar, hex_=f.role != "discriminator")
            out.append(f"\tproto_put_{f.scalar.name}({at(f, None)}, {lit}); /* {f.name} */")
            continue
        if f.count:
            src = f"{obj}->{f.name}[i]"
            call = (f"proto_{f.struct.name}_put(&{src}, {at(f, 'i')});" if f.is_struct
                    else f"proto_put_{f.scalar.name}({at(f, 'i')}, {src});")
            out += [f"\tfor (size_t i = 0; i < {f.count}; i++)", f"\t\t{call}"]
        else:
            src = f"{obj}->{f.name}"
            out.append(f"\tproto_{f.struct.name}_put(&{src}, {at(f, None)});" if f.is_struct
                       else f"\tproto_put_{f.scalar.name}({at(f, None)}, {src});")
    return out


def get_lines(fields: list[Field], obj: str, skip_discriminator: bool = True) -> list[str]:
    """Read every field into `obj` ("s->" or "t."); a constant mismatch returns RANGE."""
    out: list[str] = []
    for f in fields:
        if f.role == "discriminator" and skip_discriminator:
            continue
        if f.const is not None:
            out += [f"\tif (proto_get_{f.scalar.name}({at(f, None)}) != {int_literal(f.const, f.scalar, True)})",
                    "\t\treturn UWBLOC_ERR_RANGE;"]
            continue
        if f.count:
            dst = f"{obj}{f.name}[i]"
            if f.is_struct:
                out += [f"\tfor (size_t i = 0; i < {f.count}; i++)",
                        f"\t\tif (proto_{f.struct.name}_get(&{dst}, {at(f, 'i')}) != UWBLOC_OK)",
                        "\t\t\treturn UWBLOC_ERR_RANGE;"]
            else:
                out += [f"\tfor (size_t i = 0; i < {f.count}; i++)",
                        f"\t\t{dst} = proto_get_{f.scalar.name}({at(f, 'i')});"]
        else:
            dst = f"{obj}{f.name}"
            if f.is_struct:
                out += [f"\tif (proto_{f.struct.name}_get(&{dst}, {at(f, None)}) != UWBLOC_OK)",
                        "\t\treturn UWBLOC_ERR_RANGE;"]
            else:
                out.append(f"\t{dst} = proto_get_{f.scalar.name}({at(f, None)});")
    return out


def layout_comment(title: str, doc: str, fields: list[Field]) -> list[str]:
    out = [f"/* {title}" + (f": {doc}" if doc else "")]
    for f in fields:
        tname = f.struct.name if f.is_struct else f.scalar.name
        if f.count:
            tname += f"[{f.count}]"
        extra = ""
        if f.const is not None:
            extra = f" = 0x{f.const:X}" if f.role != "discriminator" else f" = {f.const}"
        elif f.check_min is not None or f.check_max is not None:
            extra = f" in {f.lo}..{f.hi}"
        elif f.enum is not None:
            extra = f" (enum {f.enum.name})"
        elif f.flags is not None:
            extra = f" (flags {f.flags.name})"
        out.append(f" * {f.offset:4d} {f.size:3d}  {f.name}: {tname}{extra}")
    out.append(" */")
    return out


# --------------------------------------------------------------------------------------------
# proto_common.h


BYTE_HELPERS = """\
/* Little-endian byte helpers: the wire format never depends on the host's endianness or
 * alignment, and floats go through memcpy (no pointer punning). */
static inline void proto_put_u8(uint8_t *p, uint8_t v) { p[0] = v; }
static inline void proto_put_u16(uint8_t *p, uint16_t v)
{
	p[0] = (uint8_t)v;
	p[1] = (uint8_t)(v >> 8);
}
static inline void proto_put_u32(uint8_t *p, uint32_t v)
{
	p[0] = (uint8_t)v;
	p[1] = (uint8_t)(v >> 8);
	p[2] = (uint8_t)(v >> 16);
	p[3] = (uint8_t)(v >> 24);
}
static inline void proto_put_u64(uint8_t *p, uint64_t v)
{
	proto_put_u32(p, (uint32_t)v);
	proto_put_u32(p + 4, (uint32_t)(v >> 32));
}
static inline void proto_put_i8(uint8_t *p, int8_t v) { proto_put_u8(p, (uint8_t)v); }
static inline void proto_put_i16(uint8_t *p, int16_t v) { proto_put_u16(p, (uint16_t)v); }
static inline void proto_put_i32(uint8_t *p, int32_t v) { proto_put_u32(p, (uint32_t)v); }
static inline void proto_put_i64(uint8_t *p, int64_t v) { proto_put_u64(p, (uint64_t)v); }
static inline void proto_put_f32(uint8_t *p, float v)
{
	uint32_t u;
	memcpy(&u, &v, sizeof u);
	proto_put_u32(p, u);
}
static inline void proto_put_f64(uint8_t *p, double v)
{
	uint64_t u;
	memcpy(&u, &v, sizeof u);
	proto_put_u64(p, u);
}

static inline uint8_t proto_get_u8(const uint8_t *p) { return p[0]; }
static inline uint16_t proto_get_u16(const uint8_t *p)
{
	return (uint16_t)((uint16_t)p[0] | (uint16_t)((uint16_t)p[1] << 8));
}
static inline uint32_t proto_get_u32(const uint8_t *p)
{
	return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}
static inline uint64_t proto_get_u64(const uint8_t *p)
{
	return (uint64_t)proto_get_u32(p) | ((uint64_t)proto_get_u32(p + 4) << 32);
}
/* Two's complement on every target uwbloc runs on (C23 requires it). */
static inline int8_t proto_get_i8(const uint8_t *p) { return (int8_t)proto_get_u8(p); }
static inline int16_t proto_get_i16(const uint8_t *p) { return (int16_t)proto_get_u16(p); }
static inline int32_t proto_get_i32(const uint8_t *p) { return (int32_t)proto_get_u32(p); }
static inline int64_t proto_get_i64(const uint8_t *p) { return (int64_t)proto_get_u64(p); }
static inline float proto_get_f32(const uint8_t *p)
{
	uint32_t u = proto_get_u32(p);
	float v;
	memcpy(&v, &u, sizeof v);
	return v;
}
static inline double proto_get_f64(const uint8_t *p)
{
	uint64_t u = proto_get_u64(p);
	double v;
	memcpy(&v, &u, sizeof v);
	return v;
}
"""


def common_header(spec: Spec) -> str:
    L: list[str] = [f"/* {BANNER} */",
                    f"/* uwbloc wire protocol version {spec.version}: constants, error codes, enums, flags,",
                    " * little-endian helpers and the structs shared by messages. */",
                    "#ifndef UWBLOC_PROTO_COMMON_H", "#define UWBLOC_PROTO_COMMON_H", "",
                    '#include "uwbloc/port.h"', "", "#include <stddef.h>", "#include <stdint.h>",
                    "#include <string.h>", "",
                    f"#define PROTO_VERSION {spec.version}",
                    f"#define PROTO_SPEC_HASH 0x{spec.spec_hash:08x}u /* layout hash of the whole spec */", "",
                    "/* A core written against another spec version must not build against these headers. */",
                    "#if defined(UWBLOC_CORE_EXPECTS_PROTO) && UWBLOC_CORE_EXPECTS_PROTO != PROTO_VERSION",
                    f'#error "uwbloc/proto headers are protocol version {spec.version} but UWBLOC_CORE_EXPECTS_PROTO differs: '
                    'regenerate them (python protocol/generate.py) or update the core"',
                    "#endif", ""]
    if spec.constants:
        L.append("/* Constants */")
        for c in spec.constants:
            L.append(f"#define {macro(c.name)} {constant_literal(c.value, c.hex)}{comment(c.doc)}")
        L.append("")
    if spec.parameters:
        L.append("/* Engine parameters: the one table of timeouts, gaps and tries that the firmware images,")
        L.append(" * the simulator and replay all use (not part of the spec hash: no byte on a link depends")
        L.append(" * on them). */")
        for c in spec.parameters:
            L.append(f"#define {macro('param', c.name)} {param_literal(c.value)}{comment(c.doc)}")
        L.append("")
    if spec.errors:
        L.append("/* Error codes: every function of the core returns 0 or one of these. */")
        L.append("enum uwbloc_error {")
        for err in spec.errors:
            name = "UWBLOC_OK" if err.name == "OK" else f"UWBLOC_ERR_{err.name}"
            L.append(f"\t{name} = {err.value},{comment(err.doc)}")
        L += ["};", ""]
    for e in spec.enums.values():
        L.append(f"/* {e.doc} */" if e.doc else f"/* enum {e.name} */")
        L.append(f"enum proto_{e.name} {{")
        for v in e.values:
            L.append(f"\t{macro(e.name, v.name)} = {int_literal(v.value, None, v.hex)},")
        L += ["};", f"static inline int proto_{e.name}_is_valid(int64_t v)", "{", "\tswitch (v) {"]
        L += [f"\tcase {v.value}:" for v in e.values]
        L += ["\t\treturn 1;", "\tdefault:", "\t\treturn 0;", "\t}", "}", ""]
    for fl in spec.flags.values():
        L.append(f"/* {fl.doc} */" if fl.doc else f"/* flags {fl.name} */")
        for b in fl.bits:
            L.append(f"#define {macro(fl.name, b.name)} {mask_literal(b.value)}{comment(b.doc)}")
        L += [f"#define {macro(fl.name, 'ALL')} {mask_literal(fl.mask)}", ""]
    L.append(BYTE_HELPERS)
    for st in spec.structs.values():
        L += struct_block(st)
    L += ["#endif", ""]
    return "\n".join(L)


def struct_block(st: StructDef) -> list[str]:
    L = layout_comment(f"struct {st.name} ({plural(st.size, 'byte')})", st.doc, st.fields)
    L.append(f"#define {macro(st.name, 'SIZE')} {st.size}")
    L.append(f"struct proto_{st.name} {{")
    L += [member_decl(f) for f in st.members] or ["\tuint8_t unused; /* C11 has no empty structs */"]
    L += ["};", ""]
    name, obj = f"proto_{st.name}", f"struct proto_{st.name}"
    checks = check_lines(st.fields, "s")
    L += ["/* 0, or UWBLOC_ERR_RANGE when a field is out of its range. */",
          f"static inline int {name}_check(const {obj} *s)", "{"]
    L += checks if checks else ["\t(void)s;"]
    L += ["\treturn UWBLOC_OK;", "}", "",
          f"/* Writes {st.size} bytes at p (constants included); check first, see {name}_check(). */",
          f"static inline void {name}_put(const {obj} *s, uint8_t *p)", "{"]
    puts = put_lines(st.fields, "s")
    L += puts if any(f.is_member for f in st.fields) else ["\t(void)s;"] + puts
    L += ["}", "",
          f"/* Reads {st.size} bytes at p: 0, or UWBLOC_ERR_RANGE for a wrong constant or a value out of",
          " * range (*s is written only on success). */",
          f"static inline int {name}_get({obj} *s, const uint8_t *p)", "{", f"\t{obj} t;"]
    L += get_lines(st.fields, "t.")
    if st.needs_placeholder:
        L.append("\tt.unused = 0;")
    if checks:
        L += [f"\tif ({name}_check(&t) != UWBLOC_OK)", "\t\treturn UWBLOC_ERR_RANGE;"]
    L += ["\t*s = t;", "\treturn UWBLOC_OK;", "}", ""]
    return L


# --------------------------------------------------------------------------------------------
# proto_<link>.h


def link_header(spec: Spec, link: Link) -> str:
    guard = f"UWBLOC_PROTO_{link.name.upper()}_H"
    L = [f"/* {BANNER} */", f"/* Link {link.name}: {link.doc} */" if link.doc else f"/* Link {link.name} */",
         f"#ifndef {guard}", f"#define {guard}", "", '#include "uwbloc/proto/proto_common.h"', "",
         f"#define {macro(link.name, 'MAX_SIZE')} {link.max_size} /* largest message the link carries */",
         f"#define {macro(link.name, 'LARGEST_SIZE')} {link.largest_message} /* largest message defined */",
         f"#define {macro(link.name, 'HEADER_SIZE')} {link.type_offset}",
         f"#define {macro(link.name, 'TYPE_OFFSET')} {link.type_offset}"]
    if link.trailer:
        L.append(f"#define {macro(link.name, 'TRAILER_SIZE')} {link.trailer.size}"
                 f" /* {link.trailer.name}: {link.trailer.crc}, not counted in message sizes */")
    L.append("")
    for m in link.messages:
        L += message_block(m)
    L += peek_block(link)
    L += ["#endif", ""]
    return "\n".join(L)


def message_block(m: Message) -> list[str]:
    name, obj, M = f"proto_{m.name}", f"struct proto_{m.name}", macro(m.name)
    L = layout_comment(f"{m.name} ({plural(m.size, 'byte')})", m.doc, m.slots)
    L += [f"#define {M}_ID {m.id} /* {macro(m.link.disc_enum.name, m.id_name)} */",
          f"#define {M}_SIZE {m.size}",
          f"#define {M}_FINGERPRINT 0x{m.fingerprint:08x}u",
          f"#define {M}_CRC_EXTRA 0x{m.crc_extra:02x}u"]
    L += [f"#define {M}_OFFSET_{f.name.upper()} {f.offset}" for f in m.fields]
    L.append(f"struct proto_{m.name} {{")
    L += [member_decl(f) for f in m.members] or ["\tuint8_t unused; /* C11 has no empty structs; ignored */"]
    L += ["};", ""]
    checks = check_lines(m.slots, "m")
    L += [f"static inline int {name}_check(const {obj} *m)", "{"]
    L += checks if checks else ["\t(void)m;"]
    L += ["\treturn UWBLOC_OK;", "}", "",
          f"/* Returns {M}_SIZE, or UWBLOC_ERR_ARG, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_RANGE (nothing written). */",
          f"static inline int {name}_encode(const {obj} *m, uint8_t *buf, size_t cap)", "{",
          "\tuint8_t *p = buf;", "\tif (m == NULL || buf == NULL)", "\t\treturn UWBLOC_ERR_ARG;",
          f"\tif (cap < {M}_SIZE)", "\t\treturn UWBLOC_ERR_NOSPACE;",
          f"\tif ({name}_check(m) != UWBLOC_OK)", "\t\treturn UWBLOC_ERR_RANGE;"]
    L += put_lines(m.slots, "m")
    L += [f"\treturn {M}_SIZE;", "}", ""]
    L += ["/* Returns 0, or UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_LONG,",
          " * UWBLOC_ERR_RANGE (checked in that order; *m is written only on success). */",
          f"static inline int {name}_decode({obj} *m, const uint8_t *buf, size_t len)", "{",
          "\tconst uint8_t *p = buf;", f"\t{obj} t;",
          "\tif (m == NULL || buf == NULL)", "\t\treturn UWBLOC_ERR_ARG;",
          f"\tif (len < {m.link.min_frame})", "\t\treturn UWBLOC_ERR_SHORT;",
          f"\tif (proto_get_{m.discriminator.scalar.name}(p + {m.type_offset}) != {M}_ID)",
          "\t\treturn UWBLOC_ERR_TYPE;",
          f"\tif (len < {M}_SIZE)", "\t\treturn UWBLOC_ERR_SHORT;",
          f"\tif (len > {M}_SIZE)", "\t\treturn UWBLOC_ERR_LONG;"]
    L += get_lines(m.slots, "t.")
    if m.needs_placeholder:
        L.append("\tt.unused = 0;")
    if checks:
        L += [f"\tif ({name}_check(&t) != UWBLOC_OK)", "\t\treturn UWBLOC_ERR_RANGE;"]
    L += ["\t*m = t;", "\treturn UWBLOC_OK;", "}", ""]
    return L


def peek_block(link: Link) -> list[str]:
    n = f"proto_{link.name}"
    L = [f"/* The type byte of a {link.name} message, or UWBLOC_ERR_SHORT / UWBLOC_ERR_ARG. */",
         f"static inline int {n}_peek_type(const uint8_t *buf, size_t len)", "{",
         "\tif (buf == NULL)", "\t\treturn UWBLOC_ERR_ARG;",
         f"\tif (len < {link.min_frame})", "\t\treturn UWBLOC_ERR_SHORT;",
         f"\treturn buf[{macro(link.name, 'TYPE_OFFSET')}];", "}", ""]
    if link.header is not None:
        h = link.header
        L += [f"/* The {h.name} of a {link.name} frame: 0, or UWBLOC_ERR_ARG / _SHORT / _RANGE. */",
              f"static inline int {n}_peek_header(struct proto_{h.name} *h, const uint8_t *buf, size_t len)", "{",
              f"\tstruct proto_{h.name} t;", "\tif (h == NULL || buf == NULL)", "\t\treturn UWBLOC_ERR_ARG;",
              f"\tif (len < {macro(h.name, 'SIZE')})", "\t\treturn UWBLOC_ERR_SHORT;",
              f"\tif (proto_{h.name}_get(&t, buf) != UWBLOC_OK)", "\t\treturn UWBLOC_ERR_RANGE;",
              "\t*h = t;", "\treturn UWBLOC_OK;", "}", ""]
    for fn, what, key in (("message_size", "encoded size", "SIZE"), ("crc_extra", "crc_extra byte", "CRC_EXTRA")):
        L += [f"/* The {what} of a {link.name} message type, or UWBLOC_ERR_TYPE. */",
              f"static inline int {n}_{fn}(uint8_t type)", "{", "\tswitch (type) {"]
        for m in link.messages:
            L += [f"\tcase {macro(m.name)}_ID:", f"\t\treturn {macro(m.name)}_{key};"]
        L += ["\tdefault:", "\t\treturn UWBLOC_ERR_TYPE;", "\t}", "}", ""]
    return L


def emit(spec: Spec) -> dict[str, str]:
    base = "firmware/common/include/uwbloc/proto/"
    out = {base + "proto_common.h": common_header(spec)}
    for link in spec.links.values():
        out[base + f"proto_{link.name}.h"] = link_header(spec, link)
    return out
