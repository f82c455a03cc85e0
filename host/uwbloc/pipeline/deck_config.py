"""The deck's configuration over the app channel: read it (app_poll CONFIG), and send the host's
(app_config_set) when it differs: the anchors it ranges, the onboard eq. 5.2 settings, the TWR
time slot and its mode, TWR (ranging) or TDoA (listening). Both pollers set their deck up here.
"""
from __future__ import annotations

from uwbloc.link.transport import Transport
from uwbloc.protocol import (MAX_ANCHORS, PROTO_VERSION, SLOT_AUTO, AppConfig, AppConfigSet, AppError, AppPoll,
                             AppType, PollKind, ProtocolError, TagMode, decode_app)

_ERR = int(AppType.ERROR)
_CONFIG = int(AppType.CONFIG)
_VERSION_AT = AppConfig.OFFSETS["proto_version"]  # the same in every version that has app_config


class PollError(RuntimeError):
    """The Crazyflie does not answer as an uwbloc deck does (one line, for the user)."""


def _version_error(version: int) -> PollError:
    return PollError(f"the Crazyflie speaks protocol version {version}, this host {PROTO_VERSION}: "
                     "flash the matching firmware")


def ask(transport: Transport, timeout_s: float, packet: bytes, want: int, tries: int = 5) -> object:
    """One request whose reply is of type `want` (or an app_error), retried `tries` times."""
    for _ in range(tries):
        reply = transport.request(packet, timeout_s, accept=lambda b: len(b) > 0 and b[0] in (want, _ERR))
        if reply is None:
            continue
        try:
            return decode_app(reply)
        except ProtocolError as e:
            if reply[0] == _CONFIG and len(reply) >= _VERSION_AT + 2:  # another version's layout
                version = int.from_bytes(reply[_VERSION_AT:_VERSION_AT + 2], "little")
                if version != PROTO_VERSION:
                    raise _version_error(version) from None
            raise PollError(f"the Crazyflie's reply is not an uwbloc message ({e})") from None
    raise PollError("the Crazyflie does not answer on the app channel (is the uwbloc app flashed?)")


def configure_deck(transport: Transport, timeout_s: float, mode: TagMode, anchor_ids: tuple[int, ...] | None = None,
                   threshold_mm: int | None = None, rho_permille: int | None = None, slot_count: int | None = None,
                   slot: int | None = None) -> AppConfig:
    """Read the deck's configuration; send ours when it differs. None keeps the deck's setting;
    slot None is the radio address's slot, which a deck already running slot_count slots keeps."""
    cfg = ask(transport, timeout_s, AppPoll(what=PollKind.CONFIG, page=0).encode(), _CONFIG)
    if isinstance(cfg, AppError):
        raise PollError(f"the Crazyflie refused the configuration request (error {cfg.code})")
    assert isinstance(cfg, AppConfig)
    if cfg.proto_version != PROTO_VERSION:
        raise _version_error(cfg.proto_version)
    onboard = tuple(cfg.anchor_ids[:cfg.anchor_count])
    count = cfg.slot_count if slot_count is None else slot_count
    if slot is not None:
        want_slot = slot
    elif count == 0:
        want_slot = 0
    else:  # the address's slot; a deck on this many slots already holds one
        want_slot = cfg.slot if count == cfg.slot_count else SLOT_AUTO
    want = (anchor_ids if anchor_ids is not None else onboard,
            cfg.threshold_mm if threshold_mm is None else threshold_mm,
            cfg.rho_permille if rho_permille is None else rho_permille, count, want_slot, mode)
    if want == (onboard, cfg.threshold_mm, cfg.rho_permille, cfg.slot_count, cfg.slot, cfg.mode):
        return cfg
    ids = want[0] + (0,) * (MAX_ANCHORS - len(want[0]))
    reply = ask(transport, timeout_s, AppConfigSet(anchor_count=len(want[0]), anchor_ids=ids, threshold_mm=want[1],
                                                   rho_permille=want[2], slot_count=count, slot=want_slot,
                                                   proto_version=PROTO_VERSION, mode=mode).encode(), _CONFIG)
    if not isinstance(reply, AppConfig):
        raise PollError(f"the Crazyflie refused mode {mode.name.lower()}, the anchors {want[0]} or time slot "
                        f"{want_slot} of {count} (error {getattr(reply, 'code', '?')}"
                        + ("; a deck without the TDoA listener refuses mode tdoa)" if mode != TagMode.TWR else ")"))
    return reply
