"""robot's one exception base: a profile, calibration or actuator problem a user can fix.

``str(err)`` reads ``path:line: message`` when a file (and line) is known, as rig's errors do.
"""
from __future__ import annotations

import os

from drivers import NoReply as LostReply  # noqa: F401  a reply that did not come: transient, for the rooms above


class RobotError(Exception):
    """Anything wrong with a robot as configured: its profile, its calibration, its actuators."""

    def __init__(self, message: str, file: str | os.PathLike | None = None, line: int | None = None):
        self.message = message
        self.file = os.fspath(file) if file is not None else None
        self.line = line
        super().__init__(message)

    def __str__(self) -> str:
        if self.file is None:
            return self.message
        return (f"{self.file}:{self.line}: " if self.line is not None else f"{self.file}: ") + self.message


class ActuatorFault(RobotError):
    """An actuator reports a fault of its own (alarm bits, torque found off, a tripped watchdog): ``names`` are the
    actuators, ``kind`` says which fault."""

    def __init__(self, message: str, names=(), kind: str = "fault"):
        super().__init__(message)
        self.names, self.kind = list(names), kind


class SupervisorStop(RobotError):
    """The supervisor stopped the run (stale input, a fault the profile says to stop on, too hot, starved supply);
    the actuators were put in the safe state first. ``kind`` names the cause."""

    def __init__(self, message: str, kind: str):
        super().__init__(message)
        self.kind = kind
