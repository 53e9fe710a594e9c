"""The motion: IKAN-style inverse kinematics, gait, retargeting and the realtime loop (imports rig and drivers)."""
from .errors import RetargetError
from .ik import Limb, ServoLimb, SolveInfo

__all__ = ["Limb", "RetargetError", "ServoLimb", "SolveInfo"]
