"""Host settings files: YAML with a `host:` section, the same keys as a scenario's."""
from __future__ import annotations

from pathlib import Path

import yaml

from uwbloc.configfile import ConfigError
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
        data = yaml.safe_load(p.read_text())
    except OSError as e:
        raise ConfigError(f"{p}: cannot read ({e.strerror or e})") from None
    except yaml.YAMLError:
        raise ConfigError(f"{p}: not valid YAML") from None
    if data is None:
        data = {}
    if not isinstance(data, dict) or set(data) - {"host"}:
        raise ConfigError(f"{p}: a host settings file is a mapping with one key, `host:`")
    return dict(data.get("host") or {})
