"""The teacher's secrets: created once, private to their owner, refused when they are not."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from uwbloc.classroom.credentials import CredentialError, load_or_create, read_private, same_secret


def test_created_once_and_private(tmp_path: Path) -> None:
    first = load_or_create(tmp_path / "t", ["cf1", "cf2"], ("observer",))
    assert first.token_created and len(first.token) >= 32
    again = load_or_create(tmp_path / "t", ["cf1", "cf2", "cf3"], ("observer",))
    assert not again.token_created and again.token == first.token
    assert again.station_keys["cf1"] == first.station_keys["cf1"] and "cf3" in again.station_keys
    assert len(set(again.station_keys.values())) == 4
    for p in (tmp_path / "t" / "token", again.key_file("cf1"), again.dictionary_file):
        assert p.stat().st_mode & 0o777 == 0o600, p
    assert (tmp_path / "t").stat().st_mode & 0o777 == 0o700
    lines = again.dictionary_file.read_text().splitlines()
    assert f"cf3:{again.station_keys['cf3']}" in lines


def test_a_readable_secret_is_refused(tmp_path: Path) -> None:
    p = tmp_path / "k"
    p.write_text("secret\n")
    os.chmod(p, 0o644)
    with pytest.raises(CredentialError, match="chmod 600"):
        read_private(p, "key")
    with pytest.raises(CredentialError, match="cannot read"):
        read_private(tmp_path / "missing", "key")


def test_comparison() -> None:
    assert same_secret("abc", "abc") and not same_secret("abd", "abc") and not same_secret(None, "abc")
