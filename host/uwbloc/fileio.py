"""Writing files for the user without destroying anything: every output (an anchors file, a
figure, a recording, `--json FILE`, '-' for stdout) goes through here.

- `check_paths` refuses, before anything is written, an output that resolves (symlinks,
  relative paths, hard links) to an input or to another output, and any path inside a folder
  that an output fills (a recording).
- `atomic_path` / `write_bytes_atomic` / `write_text_atomic` / `write_json` write to a temporary
  file beside the target and rename it into place (atomic within one directory on POSIX and
  Windows), so a crash or a full disk leaves the old file or the new one, never half of one; a
  symlinked target keeps its link and gets the new content; devices and pipes (/dev/null) are
  written in place.
- `prepare_recording_dir` lets a recording go only into a new or empty folder, or, with
  `force`, over an older recording, whose files are removed first (no stale file beside new
  ones), its Crazyflies' folders included when it is an arena's.
- `flush_periodically` flushes registered writers from a timer thread, so rows written before a
  silence reach the disk within a second even when no further row comes.
"""
from __future__ import annotations

import contextlib
import json
import os
import secrets
import sys
import threading
import time
import weakref
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any, Protocol

STDOUT = "-"


class OutputError(ValueError):
    """An output cannot go where it was asked to, or cannot be written; the message is one line
    naming the path."""


def _real(path: str | Path) -> Path:
    return Path(os.path.realpath(os.path.expanduser(str(path))))


def _same_file(a: Path, b: Path) -> bool:
    if a == b:
        return True
    try:
        return os.path.samefile(a, b)  # hard links
    except OSError:
        return False


def same_file(a: str | Path, b: str | Path) -> bool:
    """Whether two paths name one file (an existing one, or the same path once resolved)."""
    return _same_file(_real(a), _real(b))


def _inside(path: Path, folder: Path) -> bool:
    return path != folder and folder in path.parents


def check_paths(inputs: Mapping[str, str | Path | None], outputs: Mapping[str, str | Path | None],
                output_dirs: Mapping[str, str | Path | None] = {}) -> None:
    """Raise OutputError when an output is an input, two outputs are one file, or an input or
    another output lies inside an output folder. Keys are what the user typed (e.g. "--out");
    None and "-" (stdout) are skipped."""
    def named(m: Mapping[str, str | Path | None]) -> list[tuple[str, str, Path]]:
        # devices and pipes (/dev/null, /dev/stdout) hold nothing to overwrite
        return [(k, str(v), _real(v)) for k, v in m.items()
                if v is not None and str(v) != STDOUT and not _is_special(Path(v))]

    # An input that does not exist holds nothing to lose (and may be a name, as a shipped scenario's).
    ins = [(k, text, real) for k, text, real in named(inputs) if os.path.lexists(os.path.expanduser(text))]
    outs, dirs = named(outputs), named(output_dirs)
    for label, text, real in outs + dirs:
        for in_label, in_text, in_real in ins:
            if _same_file(real, in_real):
                raise OutputError(f"{label} {text} is the input {in_label} {in_text}: refusing to overwrite it "
                                  "(write somewhere else)")
    everything = outs + dirs
    for i, (label, text, real) in enumerate(everything):
        for label2, text2, real2 in everything[i + 1:]:
            if _same_file(real, real2):
                raise OutputError(f"{label} {text} and {label2} {text2} are the same file: one would replace the other")
    for label, text, real in dirs:
        for other_label, other_text, other_real in ins + outs:
            if _inside(other_real, real):
                raise OutputError(f"{other_label} {other_text} is inside {text}, the folder {label} fills: "
                                  "choose a path outside it")


# --- atomic writes ------------------------------------------------------------------------------

def _reason(e: OSError) -> str:
    return e.strerror or type(e).__name__


def _is_special(target: Path) -> bool:
    """A device, a pipe or a socket (/dev/null, /dev/stdout, a FIFO): written in place, never
    replaced by a renamed file."""
    return target.exists() and not target.is_file() and not target.is_dir()


def _mode_for(target: Path) -> int:
    """The permissions the new file gets: the old file's, else what open() would give."""
    try:
        return target.stat().st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


@contextlib.contextmanager
def atomic_path(path: str | Path, mode: int | None = None) -> Iterator[Path]:
    """A temporary path beside `path` to write to; renamed onto `path` when the block ends without
    an error, removed when it raises: a failed run leaves the old file as it was. An OSError of
    the file system (a full disk) becomes an OutputError naming `path`. `mode` (e.g. 0o600 for a
    secret) is set before the first byte is written; by default the file gets the old file's mode,
    or the one the umask gives a new file."""
    if _is_special(Path(path)):
        try:
            yield Path(path)
        except OSError as e:
            if e.errno is None:
                raise
            raise OutputError(f"cannot write {path}: {_reason(e)}") from None
        return
    target = _real(path)
    if target.is_dir():
        raise OutputError(f"cannot write {path}: it is a folder")
    # The temporary name ends like the target's, for writers that choose a format by it.
    tmp = target.parent / f".{target.stem}.{secrets.token_hex(4)}.tmp{target.suffix}"
    try:
        open(tmp, "x").close()
        if mode is not None:
            os.chmod(tmp, mode)
    except OSError as e:
        raise OutputError(f"cannot write {path}: {_reason(e)}") from None
    try:
        yield tmp
        os.chmod(tmp, _mode_for(target) if mode is None else mode)
        os.replace(tmp, target)
    except OSError as e:
        if e.errno is None:  # an error of the writer's own (it names its file), not the disk's
            raise
        raise OutputError(f"cannot write {path}: {_reason(e)}") from None
    finally:
        tmp.unlink(missing_ok=True)


def write_bytes_atomic(path: str | Path, data: bytes) -> None:
    """`data` into `path`, all or nothing (see atomic_path), on the disk before the rename."""
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        if not _is_special(tmp):  # a device or a pipe has nothing to sync
            os.fsync(f.fileno())


def write_text_atomic(path: str | Path, text: str) -> None:
    """`text` (UTF-8) into `path`, all or nothing."""
    write_bytes_atomic(path, text.encode("utf-8"))


def write_json(path_or_dash: str | Path | None, obj: Any) -> None:
    """`obj` as indented JSON into the file (atomically), or onto stdout for '-'; nothing for
    None. Numbers numpy hands over (float32, int64 scalars) are written as plain floats."""
    if path_or_dash is None:
        return
    text = json.dumps(obj, indent=2, default=float) + "\n"
    if str(path_or_dash) == STDOUT:
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    write_text_atomic(path_or_dash, text)


def make_folder(path: str | Path, label: str) -> Path:
    """The folder `path`, created if missing; OutputError when it is a file or cannot be made."""
    d = Path(path)
    if d.exists() and not d.is_dir():
        raise OutputError(f"{label} {path}: is a file, not a folder")
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"{label} {path}: cannot create the folder ({_reason(e)})") from None
    return d


# --- recording folders ------------------------------------------------------------------------

def prepare_recording_dir(folder: str | Path, force: bool, recording_files: Iterable[str],
                          is_recording: bool, inner: Mapping[str, bool] = {}) -> None:
    """Make `folder` ready for a new recording: a new or empty folder as it is; an older recording
    (is_recording) only with `force`, its `recording_files` removed first; anything else refused.
    `inner`: the subfolders that are (or will be) recordings of their own (an arena's
    Crazyflies, name -> whether it holds one): cleared the same way, emptied ones removed.
    Everything is checked before anything is removed."""
    d = Path(folder)
    if d.exists() and not d.is_dir():
        raise OutputError(f"--out {folder}: is a file, not a folder")
    if not d.exists():
        return
    try:
        present = [p.name for p in d.iterdir()]
    except OSError as e:
        raise OutputError(f"--out {folder}: cannot look inside ({_reason(e)})") from None
    if not present:
        return
    if not is_recording:
        raise OutputError(f"--out {folder}: the folder is not empty and holds no recording: choose a new folder")
    if not force:
        raise OutputError(f"--out {folder}: holds a recording already: --force replaces it, or choose a new folder")
    files = set(recording_files)
    subs: list[Path] = []
    for name, sub_is_recording in inner.items():
        sub = d / name
        if sub.is_symlink() or (sub.exists() and not sub.is_dir()):
            raise OutputError(f"--out {folder}: {name} is not a folder of its own (a link or a file), where the "
                              f"recording of the Crazyflie {name} goes: choose a new folder")
        if sub.is_dir():
            try:
                busy = any(sub.iterdir())
            except OSError as e:
                raise OutputError(f"--out {folder}: cannot look inside {name} ({_reason(e)})") from None
            if busy and not sub_is_recording:
                raise OutputError(f"--out {folder}: {name} holds files that are not a recording: choose a new folder")
            subs.append(sub)
    for target in (d, *subs):
        _remove_recording_files(target, files, folder)
    for sub in subs:
        with contextlib.suppress(OSError):  # a folder with files of the user's own stays
            sub.rmdir()


def _remove_recording_files(d: Path, names: set[str], folder: str | Path) -> None:
    for name in sorted(names & {p.name for p in d.iterdir()}):
        p = d / name
        try:
            if p.is_file() or p.is_symlink():
                p.unlink()
        except OSError as e:
            raise OutputError(f"--out {folder}: cannot remove the old {p.relative_to(folder)} ({_reason(e)})") from None


# --- flushing on a timer ----------------------------------------------------------------------

class Flushable(Protocol):
    def flush_if_due(self) -> None: ...


_TICK_S = 0.25
_registered: weakref.WeakSet[Any] = weakref.WeakSet()
_lock = threading.Lock()
_thread: threading.Thread | None = None


def _flusher() -> None:
    while True:
        time.sleep(_TICK_S)
        with _lock:
            items = list(_registered)
        for item in items:
            try:
                item.flush_if_due()
            except (OSError, ValueError):  # closed under us, or a full disk the writer reports itself
                pass


def flush_periodically(item: Flushable) -> None:
    """Call item.flush_if_due() every quarter second until the item is garbage or unregistered."""
    global _thread
    with _lock:
        _registered.add(item)
        if _thread is None:
            _thread = threading.Thread(target=_flusher, name="uwbloc flush", daemon=True)
            _thread.start()


def stop_flushing(item: Flushable) -> None:
    with _lock:
        _registered.discard(item)
