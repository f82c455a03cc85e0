"""The portable C firmware core (firmware/common), compiled into this package through cffi.

`engines` wraps the C engines for Python callers (the simulator, tests); `ffi` and `lib` give
raw access.
"""
from uwbloc._core import ffi, lib

__all__ = ["ffi", "lib"]
