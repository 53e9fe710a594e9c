"""IKAN-style analytic inverse kinematics: SRS limbs (arms, legs) and reduced-DOF servo limbs, batch-first.

    limb = Limb(skeleton, "l_shoulder", "l_elbow", "l_radiocarpal")
    q, info = limb.solve(targets)          # (N, 3) end-joint positions, metres, base frame -> (N, 3, 4) rotations
    limb.forward(q)                        # -> (N, 3)

Two backends give the same answers (to ~1e-14, flags identical): the compiled numba kernel (:mod:`.kernel`, the
default where numba is installed) and the numpy reference path (``Limb(..., backend="numpy")``).
"""
from .limb import Limb
from .solveinfo import SolveInfo
from .servo_limb import ServoLimb
from .spherical import SphericalLimits

__all__ = ["Limb", "ServoLimb", "SolveInfo", "SphericalLimits"]
