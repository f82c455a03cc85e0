"""Host settings files: YAML with a `host:` section, the same keys as a scenario's."""
from __future__ import annotations

from pathlib import Path

from uwbloc.configfile import ConfigError
from uwbloc.inputs import InputFileError, load_yaml_file
from uwbloc.pipeline.runner import HostSettings
from uwbloc.scenario import parse_host


def load_host_config(path: str | None) -> HostSettings:
    if path is None:
        return parse_host({})
    return parse_host(read_host_section(path), f"{path}: host")


def read_host_section(path: str) -> dict:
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
        raise ConfigError(f"{p}: host: expected a mapping of settings, got {type(host).__name__}")
    return dict(host)
