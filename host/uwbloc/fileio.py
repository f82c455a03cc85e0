"""Writing user files: every output (an anchors file, a figure, `--json FILE`, '-' for stdout)
goes through here so that a reader never sees half of one and an input is never overwritten by
mistake. A file is written to a temporary name beside the target, then renamed over it (a rename
within one directory is atomic on POSIX and Windows)."""
from __future__ import annotations

import json
import os
import secrets
import sys
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any


class WriteError(OSError):
    """A result file cannot be written; the message names it and says why (one line)."""


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path beside `path` to write to; renamed onto `path` when the block ends
    without an exception, removed otherwise."""
    target = Path(path)
    # The temporary name ends like the target's, for writers that choose a format by it. It is
    # created with open(x), so the file gets the umask's mode (mkstemp's would be 0600).
    tmp = target.parent / f".{target.stem}.{secrets.token_hex(4)}.tmp{target.suffix}"
    try:
        open(tmp, "x").close()
    except OSError as e:  # name the file the caller asked for, not the temporary one
        raise type(e)(e.errno, e.strerror, str(target)) from None
    try:
        yield tmp
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text_atomic(path: str | Path, text: str) -> None:
    """`text` (UTF-8) into `path`, all or nothing."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def write_json(path_or_dash: str | Path | None, obj: Any) -> None:
    """`obj` as indented JSON into the file (atomically), or onto stdout for '-'; nothing for
    None. Numbers numpy hands over (float32, int64 scalars) are written as plain floats."""
    if path_or_dash is None:
        return
    text = json.dumps(obj, indent=2, default=float) + "\n"
    if str(path_or_dash) == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    try:
        write_text_atomic(path_or_dash, text)
    except OSError as e:
        raise WriteError(f"cannot write {path_or_dash}: {e.strerror or e}") from None


def same_file(a: str | Path, b: str | Path) -> bool:
    """Whether two paths name one file (an existing one, or the same path once resolved)."""
    pa, pb = Path(a), Path(b)
    try:
        if pa.exists() and pb.exists():
            return os.path.samefile(pa, pb)
    except OSError:
        pass
    return pa.resolve() == pb.resolve()


def output_is_not_input(output: str | Path, inputs: Iterable[str | Path | None]) -> str | None:
    """The input `output` would overwrite, or None."""
    for p in inputs:
        if p is not None and same_file(output, p):
            return str(p)
    return None
