"""Errors the CLI reports as one line on stderr with exit code 2 (bad input of any kind)."""
from __future__ import annotations


class UserError(Exception):
    """Something the user gave us is wrong; the message names it."""


def user_error_types() -> tuple[type[BaseException], ...]:
    """Every exception type that means "bad input", not "bug": printed in one line."""
    from uwbloc.anchors import AnchorFileError
    from uwbloc.calibrate.errors import CalibrationError
    from uwbloc.configfile import ConfigError
    from uwbloc.estimate.types import BatchError
    from uwbloc.fileio import OutputError
    from uwbloc.inputs import InputFileError
    from uwbloc.link.transport import LinkError
    from uwbloc.pipeline.deck_config import PollError
    from uwbloc.protocol import ProtocolError
    from uwbloc.recording import InputError, RecordingError
    from uwbloc.tune.evaluate import TuneError

    return (UserError, AnchorFileError, ConfigError, BatchError, LinkError, PollError, ProtocolError,
            RecordingError, InputError, CalibrationError, TuneError, InputFileError, OutputError,
            FileNotFoundError, PermissionError, IsADirectoryError, *_classroom_errors())


def _classroom_errors() -> tuple[type[BaseException], ...]:
    try:
        from uwbloc.classroom.areas import AreaError
        from uwbloc.classroom.bus import BusError
        from uwbloc.classroom.credentials import CredentialError
        from uwbloc.classroom.dashboard.server import DashboardError
        from uwbloc.classroom.keys import KeySpaceError
        from uwbloc.classroom.mocap import MocapError
        from uwbloc.classroom.registry import RegistryError
        from uwbloc.classroom.uwb_manager import ManagerError
    except ImportError:  # the classroom's libraries are missing: its commands say so themselves
        return ()
    return (AreaError, BusError, CredentialError, DashboardError, KeySpaceError, MocapError, RegistryError,
            ManagerError)
