"""DW1000 PHY timing (DW1000 User Manual, the appendix on frame duration).

A frame is preamble + SFD, then the PHY header, then the data with Reed-Solomon parity:
    T = (Npre + Nsfd) * Tpsym + 21 * Tphr + (8L + 48 * ceil(8L / 330)) * Tdsym
with L the frame length in bytes including the 2-byte FCS. Timestamps mark the RMARKER, the
start of the PHY header, i.e. (Npre + Nsfd) * Tpsym after the frame starts.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

PREAMBLE_SYMBOL_S = {64: 1017.63e-9, 16: 993.59e-9}  # by PRF in MHz
# data rate (kbps) -> (data symbol, PHR symbol, SFD length in symbols)
RATE = {
    6800: (128.21e-9, 1025.64e-9, 8),
    850: (1025.64e-9, 1025.64e-9, 8),
    110: (8205.13e-9, 8205.13e-9, 64),
}
PREAMBLE_LENGTHS = (64, 128, 256, 512, 1024, 1536, 2048, 4096)
FCS_BYTES = 2


@dataclass(frozen=True)
class PhyMode:
    data_rate_kbps: int = 6800
    prf_mhz: int = 64
    preamble_symbols: int = 128

    def __post_init__(self) -> None:
        if self.data_rate_kbps not in RATE:
            raise ValueError(f"data_rate_kbps must be one of {sorted(RATE)}, not {self.data_rate_kbps}")
        if self.prf_mhz not in PREAMBLE_SYMBOL_S:
            raise ValueError(f"prf_mhz must be 16 or 64, not {self.prf_mhz}")
        if self.preamble_symbols not in PREAMBLE_LENGTHS:
            raise ValueError(f"preamble_symbols must be one of {PREAMBLE_LENGTHS}, not {self.preamble_symbols}")

    @property
    def rmarker_s(self) -> float:
        """From the start of the frame to its RMARKER (end of SFD)."""
        _, _, n_sfd = RATE[self.data_rate_kbps]
        return (self.preamble_symbols + n_sfd) * PREAMBLE_SYMBOL_S[self.prf_mhz]

    def air_time_s(self, frame_bytes: int) -> float:
        """Duration of a frame of `frame_bytes` (FCS included)."""
        return _air_time(self, frame_bytes)


@lru_cache(maxsize=512)
def _air_time(mode: PhyMode, frame_bytes: int) -> float:
    t_data, t_phr, _ = RATE[mode.data_rate_kbps]
    bits = 8 * frame_bytes
    return mode.rmarker_s + 21 * t_phr + (bits + 48 * math.ceil(bits / 330)) * t_data
