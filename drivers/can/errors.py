"""CAN errors: every one a :class:`drivers.errors.BusError` with one line saying what to install or check."""
from __future__ import annotations

from ..errors import BusError


class CanError(BusError):
    """A CAN bus or motor problem; the message names the motor (or node) and what to check."""


class MotorFault(CanError):
    """A motor reported an error code (over-temperature, over-current, ...) or a drive sent an emergency."""


class NoReply(CanError):
    """A motor or node did not answer in time."""
