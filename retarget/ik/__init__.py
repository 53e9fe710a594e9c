"""IKAN-style analytic inverse kinematics: SRS limbs (arms, legs) and reduced-DOF servo limbs, batch-first.

    limb = Limb(skeleton, "l_shoulder", "l_elbow", "l_radiocarpal")
    q, info = limb.solve(targets)          # (N, 3) end-joint positions, metres, base frame -> (N, 3, 4) rotations
    limb.forward(q)                        # -> (N, 3)
"""
from .limb import Limb, SolveInfo
from .servo_limb import ServoLimb
from .spherical import SphericalLimits

__all__ = ["Limb", "ServoLimb", "SolveInfo", "SphericalLimits"]
