"""uwbloc: ultra-wideband localization for Crazyflie quadcopters."""

__version__ = "0.1.0"
