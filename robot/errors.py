"""robot's one exception base: a profile, calibration or actuator problem a user can fix.

``str(err)`` reads ``path:line: message`` when a file (and line) is known, as rig's errors do.
"""
from __future__ import annotations

import os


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
