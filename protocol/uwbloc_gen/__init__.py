"""Generator of the uwbloc wire protocol (mavparse/mavgen-style).

`model.build()` parses and validates protocol/uwbloc.yaml once into a `Spec` that knows every
offset, size, enum, constant and fingerprint; the `emit_*` modules only format that model.
Standard library plus PyYAML only, so the generator runs before the package is installed.
"""

BANNER = "Generated from protocol/uwbloc.yaml by protocol/generate.py — do not edit."
