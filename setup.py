"""setuptools needs this file for one thing pyproject.toml cannot say: build the C core."""
from setuptools import setup

setup(cffi_modules=["host/uwbloc/core/_build.py:ffi"])
