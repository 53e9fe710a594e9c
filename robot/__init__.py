"""The robot as the user configures it: the profile, actuation, the actuator interface, calibration files, the
hardware assembly. Imports rig and drivers; nothing above it."""
from .actuator import ActuatorGroup, ActuatorState
from .errors import RobotError
from .limits import LimitError, Limits

__all__ = ["ActuatorGroup", "ActuatorState", "LimitError", "Limits", "RobotError"]
