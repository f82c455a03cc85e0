"""Reading the files users give: capped in size, decoded as UTF-8, one-line errors.

Every file a user hands to uwbloc (anchors files, scenarios, host settings, recordings, ranges,
TDoA and truth logs, uSD-card logs) goes through here, so each kind of bad file fails the same way
before any parsing starts: too large for its kind (`MAX_YAML_BYTES`, `MAX_JSON_BYTES`,
`MAX_CSV_BYTES`, `MAX_USD_LOG_BYTES`), not UTF-8 (the byte and line named), unreadable. A UTF-8
byte-order mark is accepted and dropped.

YAML is read in one dialect everywhere (`load_yaml`): duplicate keys are refused (PyYAML keeps
the last one silently), aliases are refused (a few lines of them expand to gigabytes), and
numbers follow YAML 1.2's core schema: `1e-05` is a float (YAML 1.1 reads an exponent without a
dot as a string), `0123` is decimal 123 and `1:30` a string (YAML 1.1 reads octal and base 60).
`yaml_float` writes a float so that this reader and plain YAML 1.1 readers (cfclient) both read
it back unchanged.
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
import re
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

import yaml

#: A scenario or settings file is a few kilobytes, an anchors file less than one.
MAX_YAML_BYTES = 1 << 20
#: meta.json and metrics.json of a recording.
MAX_JSON_BYTES = 16 << 20
#: A recording's CSV files grow by about 12 kB per second of flight per file: 256 MiB is hours.
MAX_CSV_BYTES = 256 << 20
#: A Crazyflie uSD-card event log: 16 MB hold 5 minutes with the IMU logged at 1 kHz, so 64 MiB
#: are 20 minutes, three batteries' worth (the card starts a new file at every power-up). The
#: decoder holds the whole file and its events in memory.
MAX_USD_LOG_BYTES = 64 << 20


class InputFileError(ValueError):
    """A file the user gave cannot be read as what it should be; the message is one line naming it."""


def _size_mib(n: int) -> str:
    return f"{n / (1 << 20):.0f} MiB" if n >= 1 << 20 else f"{n / 1024:.0f} KiB"


def _reason(e: OSError) -> str:
    return e.strerror or type(e).__name__


def open_binary(path: str | Path, what: str, max_bytes: int) -> IO[bytes]:
    """The file opened for reading, after checking its size against what a real one can be."""
    p = Path(path)
    try:
        f = open(p, "rb")
    except OSError as e:
        raise InputFileError(f"{p}: cannot read {what} ({_reason(e)})") from None
    try:
        st = os.fstat(f.fileno())
    except OSError as e:
        f.close()
        raise InputFileError(f"{p}: cannot read {what} ({_reason(e)})") from None
    if st.st_size > max_bytes:
        f.close()
        raise InputFileError(f"{p}: {_size_mib(st.st_size)} is too large for {what} "
                             f"(at most {_size_mib(max_bytes)}): is it the right file?")
    return f


def _decode_error(p: Path, data: bytes, e: UnicodeDecodeError) -> InputFileError:
    line = data.count(b"\n", 0, e.start) + 1
    return InputFileError(f"{p}: not UTF-8 text (byte 0x{data[e.start]:02x} at line {line})")


def read_bytes(path: str | Path, what: str, max_bytes: int) -> bytes:
    """The whole file, at most max_bytes."""
    p = Path(path)
    with open_binary(p, what, max_bytes) as f:
        try:
            data = f.read(max_bytes + 1)  # devices and pipes have no size to check beforehand
        except OSError as e:
            raise InputFileError(f"{p}: cannot read {what} ({_reason(e)})") from None
    if len(data) > max_bytes:
        raise InputFileError(f"{p}: more than {_size_mib(max_bytes)}, too large for {what}: is it the right file?")
    return data


def read_text(path: str | Path, what: str, max_bytes: int = MAX_YAML_BYTES) -> str:
    """The whole file as text (UTF-8, a byte-order mark dropped), at most max_bytes."""
    p = Path(path)
    data = read_bytes(p, what, max_bytes)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise _decode_error(p, data, e) from None


def ends_cut(path: str | Path) -> bool:
    """The file's last line has no line end: a writer stopped in the middle of it (a crash)."""
    try:
        with open(path, "rb") as f:
            f.seek(0, os.SEEK_END)
            if f.tell() == 0:
                return False
            f.seek(-1, os.SEEK_END)
            return f.read(1) not in (b"\n", b"\r")
    except OSError:
        return False


def csv_rows(path: str | Path, what: str, max_bytes: int = MAX_CSV_BYTES) -> Iterator[tuple[int, list[str]]]:
    """(line number, cells) of every row of a CSV file, read as it goes; decoding and CSV errors
    (a NUL byte, a runaway quoted field) end in one InputFileError naming the line."""
    p = Path(path)
    with open_binary(p, what, max_bytes) as raw:
        text = io.TextIOWrapper(raw, encoding="utf-8-sig", newline="")
        reader = csv.reader(text)
        while True:
            try:
                row = next(reader)
            except StopIteration:
                return
            except UnicodeDecodeError:
                raise InputFileError(f"{p}: not UTF-8 text (near line {reader.line_num + 1})") from None
            except csv.Error as e:
                raise InputFileError(f"{p}:{reader.line_num}: not a CSV row ({e})") from None
            except OSError as e:
                raise InputFileError(f"{p}: cannot read {what} ({_reason(e)})") from None
            yield reader.line_num, row


def load_json(path: str | Path, what: str, max_bytes: int = MAX_JSON_BYTES) -> Any:
    p = Path(path)
    text = read_text(p, what, max_bytes)
    try:
        return json.loads(text)
    except (ValueError, RecursionError) as e:
        raise InputFileError(f"{p}: not valid JSON ({str(e).splitlines()[0] if str(e) else 'too deep'})") from None


# --- YAML ------------------------------------------------------------------------------------

# YAML 1.2 core schema numbers (https://yaml.org/spec/1.2.2/#1032-tag-resolution).
# Digits may be grouped with underscores (300_000), as YAML 1.1 and Python allow.
_DIGITS = r"[0-9](?:_?[0-9])*"
_INT = re.compile(rf"^[-+]?{_DIGITS}$|^0o[0-7]+$|^0x[0-9a-fA-F]+$")
_FLOAT = re.compile(rf"^[-+]?(?:\.{_DIGITS}|{_DIGITS}(?:\.(?:{_DIGITS})?)?)(?:[eE][-+]?[0-9]+)?$"
                    r"|^[-+]?\.(?:inf|Inf|INF)$|^\.(?:nan|NaN|NAN)$")
_INT_TAG = "tag:yaml.org,2002:int"
_FLOAT_TAG = "tag:yaml.org,2002:float"


class _DuplicateKey(yaml.MarkedYAMLError):
    pass


class _AliasRefused(yaml.MarkedYAMLError):
    pass


class UserYamlLoader(yaml.SafeLoader):
    """SafeLoader with YAML 1.2 numbers, no duplicate keys and no aliases (see the module doc)."""

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise _AliasRefused(None, None, f"alias *{event.anchor}: aliases are not supported", event.start_mark)
        return super().compose_node(parent, index)

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        if isinstance(node, yaml.MappingNode):
            self.flatten_mapping(node)
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                hash(key)
            except TypeError:
                continue  # the base class reports unhashable keys with their line
            line = key_node.start_mark.line + 1
            if key in seen:
                raise _DuplicateKey(None, None, f"duplicate key {key!r} (first at line {seen[key]})",
                                    key_node.start_mark)
            seen[key] = line
        return super().construct_mapping(node, deep=deep)

    def construct_yaml_int(self, node: yaml.ScalarNode) -> int:
        text = str(self.construct_scalar(node))
        if text.startswith("0o"):
            return int(text[2:], 8)
        if text.startswith("0x"):
            return int(text[2:], 16)
        return int(text, 10)

    def construct_yaml_float(self, node: yaml.ScalarNode) -> float:
        text = str(self.construct_scalar(node)).lower()
        if text.endswith(".inf"):
            return -math.inf if text.startswith("-") else math.inf
        if text == ".nan":
            return math.nan
        return float(text)


def _numbers_of_yaml_1_2(cls: type[yaml.SafeLoader]) -> None:
    resolvers = {ch: [(tag, rx) for tag, rx in lst if tag not in (_INT_TAG, _FLOAT_TAG)]
                 for ch, lst in yaml.SafeLoader.yaml_implicit_resolvers.items()}
    cls.yaml_implicit_resolvers = resolvers
    cls.add_implicit_resolver(_INT_TAG, _INT, list("-+0123456789"))
    cls.add_implicit_resolver(_FLOAT_TAG, _FLOAT, list("-+0123456789."))
    cls.add_constructor(_INT_TAG, UserYamlLoader.construct_yaml_int)
    cls.add_constructor(_FLOAT_TAG, UserYamlLoader.construct_yaml_float)


_numbers_of_yaml_1_2(UserYamlLoader)


def load_yaml(text: str, source: str) -> Any:
    """Parse YAML text in uwbloc's dialect; InputFileError names `source` and the line."""
    try:
        return yaml.load(text, Loader=UserYamlLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        where = f"line {mark.line + 1}: " if mark is not None else ""
        kind = "" if isinstance(e, (_DuplicateKey, _AliasRefused)) else "YAML syntax error: "
        raise InputFileError(f"{source}: {where}{kind}{e.problem or e.context or 'unreadable'}") from None
    except yaml.YAMLError as e:
        raise InputFileError(f"{source}: not valid YAML ({str(e).splitlines()[0]})") from None
    except RecursionError:
        raise InputFileError(f"{source}: nested too deeply to be a uwbloc file") from None
    except (ValueError, OverflowError) as e:  # a number the constructors cannot take
        raise InputFileError(f"{source}: not valid YAML ({e})") from None


def load_yaml_file(path: str | Path, what: str, max_bytes: int = MAX_YAML_BYTES) -> Any:
    return load_yaml(read_text(path, what, max_bytes), str(path))


def yaml_float(value: float) -> str:
    """`value` as YAML text that reads back as the same float in YAML 1.1 and 1.2 alike:
    Python's shortest repr, with the dot and the exponent sign YAML 1.1 needs (1e-05 -> 1.0e-05)."""
    if not math.isfinite(value):
        raise ValueError(f"{value!r} is not a finite number")
    text = repr(float(value))
    if "e" in text:
        mantissa, exponent = text.split("e")
        if "." not in mantissa:
            mantissa += ".0"
        if exponent[0] not in "+-":
            exponent = "+" + exponent
        text = f"{mantissa}e{exponent}"
    return text
