"""The `host:` section of a scenario or a host settings file, parsed into `HostSettings`.

    settings = load_host_config("host.yaml")      # a file with one key, `host:`
    settings = parse_host(mapping, "host")         # the section itself (a scenario's)

Polling, attitude, the deck's eq. 5.2 settings and its TWR time slot are read here (`HostKeys`), every other key
is the localizer's (`LocalizerConfig`); `describe_host()` documents them all. Problems raise
`ConfigError` naming the full key path. The simulator's scenario files reuse this parser for
their `host:` section; this module never imports the simulator, so `uwbloc run` on real
hardware loads none of it.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from uwbloc.configfile import ConfigError, between, opt, parse_dataclass, sub
from uwbloc.estimate.config import LocalizerConfig, describe
from uwbloc.inputs import InputFileError, load_yaml_file
from uwbloc.limits import MAX_POLL_PERIOD_MS, MAX_REQUEST_TIMEOUT_MS, MIN_POLL_PERIOD_MS, MIN_REQUEST_TIMEOUT_MS
from uwbloc.pipeline.attitude import AttitudeSettings
from uwbloc.pipeline.poller import PollSettings
from uwbloc.pipeline.runner import HostSettings
from uwbloc.pipeline.slots import check_slots

__all__ = ["HostKeys", "HostSettings", "describe_host", "load_host_config", "parse_host", "read_host_section"]


def _u16(v: int | None) -> str | None:
    return None if v is None or 0 <= v <= 0xFFFF else "must be null or in 0-65535"


def _permille(v: int | None) -> str | None:
    return None if v is None or 0 <= v <= 1000 else "must be null or in 0-1000"


@dataclass(frozen=True)
class HostKeys:
    """The host's own keys of the `host:` section (every other key is the localizer's)."""

    poll_period_ms: float = opt(15.0, "poll the distance table and the attitude this often",
                                between(MIN_POLL_PERIOD_MS, MAX_POLL_PERIOD_MS))
    request_timeout_ms: float = opt(5.0, "a request not answered within this long counts as lost",
                                    between(MIN_REQUEST_TIMEOUT_MS, MAX_REQUEST_TIMEOUT_MS))
    onboard_threshold_mm: int | None = opt(
        None, "eq. 5.2 on the deck: delta-d (mm) sent at start, 0 = off; null keeps the deck's", _u16)
    onboard_rho_permille: int | None = opt(
        None, "eq. 5.2 on the deck: rho (1/1000) sent at start; null keeps the deck's", _permille)
    slots: int | None = opt(None, "TWR time slots of the room, sent to the deck (docs/multi-tag.md); 0 = none; "
                                  "null keeps the deck's (none, or the room's it joined)")
    slot: int | None = opt(None, "this Crazyflie's slot, below `slots`; null: its radio address's last byte modulo "
                                 "`slots`")
    attitude: AttitudeSettings = sub(AttitudeSettings, "attitude corrections")


_OWN = tuple(f.name for f in dataclasses.fields(HostKeys))


def parse_host(mapping: Any, where: str = "host") -> HostSettings:
    """The `host:` section: the keys of HostKeys here, everything else is the localizer's."""
    if mapping is None:
        mapping = {}
    if not isinstance(mapping, dict):
        raise ConfigError(f"{where}: expected a mapping, got {type(mapping).__name__}")
    d = dict(mapping)
    own: HostKeys = parse_dataclass(HostKeys, {k: d.pop(k) for k in _OWN if k in d}, where)
    slot_count, slot = check_slots(own.slots, own.slot, f"{where}.")
    localizer = LocalizerConfig.from_mapping(d, where)
    return HostSettings(poll=PollSettings(own.poll_period_ms * 1e-3, own.request_timeout_ms * 1e-3),
                        attitude=own.attitude, localizer=localizer,
                        onboard_threshold_mm=own.onboard_threshold_mm, onboard_rho_permille=own.onboard_rho_permille,
                        slot_count=slot_count, slot=slot)


def describe_host() -> str:
    """Commented YAML of every `host:` key with its default (`uwbloc sim --print-host-config`)."""
    return describe(HostKeys, LocalizerConfig)


def load_host_config(path: str | Path | None) -> HostSettings:
    """The settings of a host settings file; the defaults when path is None."""
    if path is None:
        return parse_host({})
    return parse_host(read_host_section(path), f"{path}: host")


def read_host_section(path: str | Path) -> dict[str, Any]:
    """The `host:` mapping of a settings file, as written (validated by load_host_config)."""
    p = Path(path)
    try:
        data = load_yaml_file(p, "host settings")
    except InputFileError as e:
        raise ConfigError(str(e)) from None
    if data is None:
        data = {}
    if not isinstance(data, dict) or set(data) - {"host"}:
        raise ConfigError(f"{p}: a host settings file is a mapping with one key, `host:`")
    host = data.get("host") or {}
    if not isinstance(host, dict):
        raise ConfigError(f"{p}: host: expected a mapping, got {type(host).__name__}")
    return dict(host)
