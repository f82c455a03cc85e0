"""cffi `cdef` declarations of the generated C headers (host/uwbloc/core/proto_cdef.h).

cffi's parser takes no function bodies, so the static inline functions appear as prototypes;
in API mode cffi compiles a wrapper that calls the real inline function. Macros are declared
`...` so cffi reads their values from the compiled headers instead of trusting this file."""
from __future__ import annotations

from . import BANNER
from .emit_c import C_TYPES, macro
from .model import Field, Link, Message, Spec, StructDef


def _members(fields: list[Field], placeholder: bool) -> list[str]:
    out = []
    for f in fields:
        ctype = f"struct proto_{f.struct.name}" if f.is_struct else C_TYPES[f.scalar.name]
        out.append(f"\t{ctype} {f.name}{f'[{f.count}]' if f.count else ''};")
    return out or (["\tuint8_t unused;"] if placeholder else [])


def _struct(st: StructDef) -> list[str]:
    n, o = f"proto_{st.name}", f"struct proto_{st.name}"
    return ([f"#define {macro(st.name, 'SIZE')} ...", f"{o} {{"] + _members(st.members, True) + ["};",
            f"int {n}_check(const {o} *s);",
            f"void {n}_put(const {o} *s, uint8_t *p);",
            f"int {n}_get({o} *s, const uint8_t *p);", ""])


def _message(m: Message) -> list[str]:
    n, o, M = f"proto_{m.name}", f"struct proto_{m.name}", macro(m.name)
    L = [f"#define {M}_{k} ..." for k in ("ID", "SIZE", "FINGERPRINT", "CRC_EXTRA")]
    L += [f"#define {M}_OFFSET_{f.name.upper()} ..." for f in m.fields]
    L += [f"{o} {{"] + _members(m.members, True) + ["};",
          f"int {n}_check(const {o} *m);",
          f"int {n}_encode(const {o} *m, uint8_t *buf, size_t cap);",
          f"int {n}_decode({o} *m, const uint8_t *buf, size_t len);", ""]
    return L


def _link(link: Link) -> list[str]:
    n = f"proto_{link.name}"
    L = [f"/* link {link.name} */"]
    L += [f"#define {macro(link.name, k)} ..." for k in ("MAX_SIZE", "LARGEST_SIZE", "HEADER_SIZE", "TYPE_OFFSET")]
    if link.trailer:
        L.append(f"#define {macro(link.name, 'TRAILER_SIZE')} ...")
    L.append("")
    for m in link.messages:
        L += _message(m)
    L.append(f"int {n}_peek_type(const uint8_t *buf, size_t len);")
    if link.header is not None:
        L.append(f"int {n}_peek_header(struct proto_{link.header.name} *h, const uint8_t *buf, size_t len);")
    L += [f"int {n}_message_size(uint8_t type);", f"int {n}_crc_extra(uint8_t type);", ""]
    return L


def emit(spec: Spec) -> dict[str, str]:
    L = [f"/* {BANNER} */",
         "/* cffi declarations of firmware/common/include/uwbloc/proto/*.h; the builder reads this file",
         " * before the other *_cdef.h files, which use its types. */",
         "#define PROTO_VERSION ...", "#define PROTO_SPEC_HASH ..."]
    L += [f"#define {macro(c.name)} ..." for c in spec.constants]
    L += [f"#define {macro('param', c.name)} ..." for c in spec.parameters]
    L.append("")
    if spec.errors:
        names = ["UWBLOC_OK" if e.name == "OK" else f"UWBLOC_ERR_{e.name}" for e in spec.errors]
        L += ["enum uwbloc_error {"] + [f"\t{n} = {e.value}," for n, e in zip(names, spec.errors)] + ["};", ""]
    for e in spec.enums.values():
        L += [f"enum proto_{e.name} {{"] + [f"\t{macro(e.name, v.name)} = {v.value}," for v in e.values] + ["};"]
        L += [f"int proto_{e.name}_is_valid(int64_t v);", ""]
    for fl in spec.flags.values():
        L += [f"#define {macro(fl.name, b.name)} ..." for b in fl.bits] + [f"#define {macro(fl.name, 'ALL')} ...", ""]
    for t in ("u8", "i8", "u16", "i16", "u32", "i32", "u64", "i64", "f32", "f64"):
        L.append(f"void proto_put_{t}(uint8_t *p, {C_TYPES[t]} v);")
        L.append(f"{C_TYPES[t]} proto_get_{t}(const uint8_t *p);")
    L.append("")
    for st in spec.structs.values():
        L += _struct(st)
    for link in spec.links.values():
        L += _link(link)
    return {"host/uwbloc/core/proto_cdef.h": "\n".join(L).rstrip() + "\n"}
