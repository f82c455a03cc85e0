#!/usr/bin/env python3
"""Regenerate every output of the packet spec: `python protocol/generate.py`.

Parses protocol/uwbloc.yaml once into a model (uwbloc_gen/model.py), has each emitter format it,
and rewrites the outputs in place. Deterministic: the same spec gives byte-identical files.
  --check      write nothing; exit 1 if an output is missing or differs (CI freshness check)
  --spec PATH  read another spec (tests)      --root DIR  write under DIR instead of the repo
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from uwbloc_gen import emit_c, emit_cdef, emit_golden, emit_py  # noqa: E402
from uwbloc_gen.model import Spec, SpecError, loads  # noqa: E402

ROOT = HERE.parent
SPEC = HERE / "uwbloc.yaml"


def render(spec: Spec) -> dict[str, str]:
    """Every output, keyed by its path relative to the repository root."""
    out: dict[str, str] = {}
    for emitter in (emit_c, emit_cdef, emit_py, emit_golden):
        out.update(emitter.emit(spec))
    return out


def load_spec(path: Path, source: str) -> Spec:
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise SpecError(f"{source}: cannot read: {exc.strerror}") from None
    return loads(text, source)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--spec", type=Path, default=SPEC)
    ap.add_argument("--root", type=Path, default=ROOT)
    args = ap.parse_args(argv)
    spec_path = args.spec.resolve()
    # Errors name the spec the way a reader of the repository knows it.
    source = str(spec_path.relative_to(ROOT)) if spec_path.is_relative_to(ROOT) else str(args.spec)
    try:
        outputs = render(load_spec(spec_path, source))
    except SpecError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    stale = []
    for rel, text in outputs.items():
        path = args.root / rel
        old = path.read_bytes() if path.exists() else None
        new = text.encode("utf-8")
        if old == new:
            continue
        stale.append(rel)
        if not args.check:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(new)
    if args.check and stale:
        print("stale generated files (run python protocol/generate.py):\n  " + "\n  ".join(stale), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
