"""The uwbloc wire protocol: generated messages (generated.py, from protocol/uwbloc.yaml), the
short-address plan, the serial framing to the base station and the 802.15.4 FCS."""
from .addresses import ID_MAX, anchor_address, anchor_id_of, tag_address
from .fcs import FCS_SIZE, crc16_kermit, fcs_append, fcs_check
from .framing import FRAME_MAX, FrameReader, FrameStats, encode_frame, frame_crc
from .generated import *  # noqa: F403 - the generated module is the API
from .generated import __all__ as _generated_all

__all__ = [
    *_generated_all,
    "ID_MAX", "anchor_address", "anchor_id_of", "tag_address",
    "FCS_SIZE", "crc16_kermit", "fcs_append", "fcs_check",
    "FRAME_MAX", "FrameReader", "FrameStats", "encode_frame", "frame_crc",
]
