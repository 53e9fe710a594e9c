"""What a robot walk generator hands back: the walk, its actuator angles and the checks a user reads before
sending it (shared by the froude and zmp generators of :mod:`.robot`)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .walk import WalkResult


@dataclass
class RobotWalk:
    """A robot walk: the generated walk, its actuator angles and the checks a user reads before sending it."""

    result: WalkResult
    angles: np.ndarray              # (F, A) actuator angles, rad, in profile order
    min_zmp_margin: float           # m, worst over the walk (positive: the ZMP never left the feet)
    worst_position: tuple           # (actuator, how far inside its limits in rad; negative is outside)
    worst_velocity: tuple           # (actuator, peak |rate| / max_velocity)
    balance: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)  # what the generator changed to stay within limits
    profile: object = None          # the profile it was planned with (the [walk.fast] settings where the walk
                                    # switched to them): drive it with this, its stabiliser takes its settings

    @property
    def clip(self):
        return self.result.clip
