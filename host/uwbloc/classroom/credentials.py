"""The teacher's secrets: the dashboard token and one key per station, in files only its owner
can read (mode 0600, in a directory of mode 0700).

The token is created at the teacher's first start and printed once; write calls to the dashboard
carry it as `Authorization: Bearer <token>`. A station key is the Zenoh password of the station
named like its Crazyflie (the router authenticates every station with it) and also lets that
student tick "use UWB" on the student page.
"""
from __future__ import annotations

import hmac
import os
import secrets
import stat
from dataclasses import dataclass
from pathlib import Path

from uwbloc.fileio import atomic_path
from uwbloc.inputs import InputFileError, read_text

from . import keys

TOKEN_FILE = "token"
STATIONS_DIR = "stations"
DICTIONARY_FILE = "stations.users"
KEY_SUFFIX = ".key"
#: A token or key is one line of a few dozen characters.
MAX_SECRET_BYTES = 4096


class CredentialError(ValueError):
    """A secret file is missing, unreadable or too open (one line)."""


def write_private(path: str | Path, text: str) -> None:
    """Write text so that only the owner can ever read it (0600 before the first byte is in),
    all or nothing (fileio.atomic_path)."""
    with atomic_path(path, mode=0o600) as tmp:
        tmp.write_text(text, encoding="utf-8")


def read_private(path: str | Path, what: str) -> str:
    path = Path(path)
    try:
        st = path.stat()
    except OSError as e:
        raise CredentialError(f"{path}: cannot read the {what} ({e.strerror})") from None
    try:
        value = read_text(path, what, MAX_SECRET_BYTES).strip()
    except InputFileError as e:
        raise CredentialError(str(e)) from None
    if st.st_mode & (stat.S_IRWXG | stat.S_IRWXO):
        raise CredentialError(f"{path}: the {what} is readable by others (mode {stat.S_IMODE(st.st_mode):o}); "
                              f"chmod 600 {path}")
    if not value:
        raise CredentialError(f"{path}: the {what} is empty")
    return value


def new_secret() -> str:
    return secrets.token_urlsafe(24)


def same_secret(given: str | None, expected: str) -> bool:
    return given is not None and hmac.compare_digest(given.encode(), expected.encode())


@dataclass
class TeacherSecrets:
    directory: Path
    token: str
    token_created: bool          # True on the first start: the caller prints it, once
    station_keys: dict[str, str]

    @property
    def dictionary_file(self) -> Path:
        return self.directory / DICTIONARY_FILE

    def key_file(self, station: str) -> Path:
        return self.directory / STATIONS_DIR / f"{station}{KEY_SUFFIX}"


def load_or_create(directory: str | Path, stations: list[str], readers: tuple[str, ...] = ()) -> TeacherSecrets:
    """The token and a key for every station (and read-only user), creating what is missing.
    Rewrites the router's user file from them."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    os.chmod(d, 0o700)
    token_path = d / TOKEN_FILE
    created = not token_path.exists()
    if created:
        write_private(token_path, new_secret() + "\n")
    token = read_private(token_path, "teacher token")
    sdir = d / STATIONS_DIR
    sdir.mkdir(exist_ok=True)
    os.chmod(sdir, 0o700)
    station_keys = {}
    for name in (*stations, *readers):
        keys.check_name(name)
        kp = sdir / f"{name}{KEY_SUFFIX}"
        if not kp.exists():
            write_private(kp, new_secret() + "\n")
        station_keys[name] = read_private(kp, f"key of station {name}")
    write_private(d / DICTIONARY_FILE, "".join(f"{n}:{k}\n" for n, k in station_keys.items()))
    return TeacherSecrets(d, token, created, station_keys)


def default_state_dir() -> Path:
    base = os.environ.get("XDG_STATE_HOME") or os.path.join(os.path.expanduser("~"), ".local", "state")
    return Path(base) / "uwbloc" / "teacher"
