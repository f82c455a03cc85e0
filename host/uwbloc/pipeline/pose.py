"""What the pipeline hands a controller: one timestamped pose (seed 4.1.2, fig. 4.2b)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Pose:
    t: float                      # host time (s) the pose is valid for
    position: np.ndarray          # (3,) m, in the anchors' frame
    velocity: np.ndarray | None   # (3,) m/s when the filter has a motion model
    roll_deg: float | None        # corrected onboard attitude, None until the first reply
    pitch_deg: float | None
    yaw_deg: float | None
    status: str                   # "ok" is safe to fly on; see PositionEstimate.status
    latency_s: float              # from the newest ranging used to this pose's delivery
    covariance: np.ndarray | None = None  # (3, 3) m^2 of the position, None when the method has none

    @property
    def ok(self) -> bool:
        return self.status == "ok"
