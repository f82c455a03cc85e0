"""Benchmarks behind `uwbloc bench`."""
