"""robot's one exception base: a profile, calibration or actuator problem a user can fix."""
from __future__ import annotations


class RobotError(Exception):
    """Anything wrong with a robot as configured: its profile, its calibration, its actuators."""
