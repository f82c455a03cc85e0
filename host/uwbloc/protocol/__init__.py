"""The uwbloc wire protocol: generated messages (generated.py, from protocol/uwbloc.yaml), the
serial framing to the base station and the 802.15.4 FCS."""
from .fcs import FCS_SIZE, crc16_kermit, fcs_append, fcs_check
from .framing import FRAME_MAX, FrameReader, FrameStats, encode_frame, frame_crc
from .generated import *  # noqa: F403 - the generated module is the API
from .generated import __all__ as _generated_all

__all__ = [
    *_generated_all,
    "FCS_SIZE", "crc16_kermit", "fcs_append", "fcs_check",
    "FRAME_MAX", "FrameReader", "FrameStats", "encode_frame", "frame_crc",
]
