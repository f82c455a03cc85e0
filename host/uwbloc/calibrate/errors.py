"""The calibration's one-line errors (the CLI prints them and exits with code 2)."""
from __future__ import annotations


class CalibrationError(ValueError):
    """The base station, the serial port or the measured distances do not allow a calibration;
    the message names what is wrong."""
