"""IKAN-style analytic inverse kinematics: SRS limbs (arms, legs) and reduced-DOF servo limbs, batch-first."""
from .limb import Limb, SolveInfo
from .spherical import SphericalLimits

__all__ = ["Limb", "SolveInfo", "SphericalLimits"]
