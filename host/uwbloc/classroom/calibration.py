"""The dashboard's "Run" button (seed 4.2, 4.3): one self-localization through the base station,
the same chain as `uwbloc calibrate` (serial link, pair statistics, reference frame, solvers)."""
from __future__ import annotations

import random
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from uwbloc.anchors import MIN_ANCHORS, AnchorSet
from uwbloc.calibrate.errors import CalibrationError
from uwbloc.calibrate.link import BaseStationLink, LocalizeRequest
from uwbloc.calibrate.solve import calibrate

#: The seed's system: six anchors, ids 1-6.
DEFAULT_IDS = (1, 2, 3, 4, 5, 6)


@dataclass(frozen=True)
class SelfLocalization:
    """Where the base station is and how to range. `port` is a serial device path, or a callable
    returning a context manager with a `path` (the simulated room's pseudo-terminal)."""
    port: str | Callable[[], Any]   # Any: a context manager with a `path` (e.g. SimSerialPort)
    anchor_ids: tuple[int, ...] = DEFAULT_IDS
    rangings: int = 20
    pair_timeout_ms: int = 50
    baud: int = 115200

    def run(self) -> AnchorSet:
        """The anchors in the seed's reference frame (anchor 1 at the origin, 3 on +x, 2 in the
        xy-plane); raises CalibrationError when fewer than four are located."""
        if isinstance(self.port, str):
            return self._range(self.port)
        with self.port() as lease:
            return self._range(lease.path)

    def _range(self, path: str) -> AnchorSet:
        req = LocalizeRequest(random.SystemRandom().randrange(1, 256), self.anchor_ids, self.rangings,
                              self.pair_timeout_ms)
        with BaseStationLink.open(path, self.baud) as link:
            link.check_ready()
            result = link.localize(req)
        cal = calibrate(result.readings, self.anchor_ids)
        if len(cal.anchors) < MIN_ANCHORS:
            missing = ", ".join(f"{a} ({why})" for a, why in sorted(cal.not_located.items()))
            raise CalibrationError(f"only {len(cal.anchors)} anchors located (not located: {missing or 'none'})")
        # a tenth of a millimetre is far below what ranging resolves
        return AnchorSet(cal.anchors.ids, np.round(cal.anchors.positions, 4))

