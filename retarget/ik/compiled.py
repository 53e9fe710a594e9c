"""Limb.solve on the compiled kernel (:mod:`.kernel`): inputs shaped for it, the rows it leaves solved by numpy.

The kernel takes base-frame targets; ``base`` transforms are applied here in numpy (a few array passes). Aiming and
two-axis (pinned) joints stay on the numpy path entirely (see :class:`~.limb.Limb`'s ``backend``).
"""
from __future__ import annotations

import numpy as np

from rig.rotation import matrix_to_quat

from .inputs import points, rotations

try:  # numba is optional: without it every limb uses the numpy path
    from . import kernel as _kernel
except ImportError:  # pragma: no cover - exercised only where numba is not installed
    _kernel = None

AVAILABLE = _kernel is not None
_NO_GOAL = np.zeros((0, 3, 3))
_NO_PREF = np.zeros(0)
_NO_REF = np.zeros((0, 3))


class CompiledLimb:
    """The kernel's constant arrays for one :class:`~.limb.Limb`."""

    def __init__(self, limb):
        self.limb = limb
        self.geo, funcs, self.lims = _kernel.pack(limb)
        self.rows, self.cols, self.wts, self.cnt, self.const, self.e1, self.table1, self.table_both = funcs
        ang2, v2 = limb.end_limits.best_angles(limb.end_zero[None])
        self.ang2_zero = np.ascontiguousarray(ang2[0], float)
        self.q2_zero = np.ascontiguousarray(matrix_to_quat(limb.end_zero), float)
        # an end rest rotation outside its limits would be rebuilt per row by the numpy path
        self.position_ok = bool(v2[0] <= 0)

    def run(self, g, goal, oriented, swivel, ref):
        """Base-frame g (N, 3) C-contiguous; goal (N, 3, 3) or None; swivel (N,) or None; ref (N, 3) or None.
        Returns (q, reached, miss, limits_ok, psi, angles, err, ori, redo)."""
        n = g.shape[0]
        q = np.empty((n, 3, 4))
        reached = np.zeros(n, np.bool_)
        limits_ok = np.zeros(n, np.bool_)
        redo = np.zeros(n, np.bool_)
        miss, psi, err, ori = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
        angles = np.empty((n, 3, 3))
        mode = 0 if swivel is None and ref is None else (2 if ref is not None else 1)
        _kernel.solve_rows(g, _NO_GOAL if goal is None else goal, oriented, mode,
                           _NO_PREF if swivel is None else swivel, _NO_REF if ref is None else ref, self.geo,
                           self.rows, self.cols, self.wts, self.cnt, self.const, self.e1, self.table1,
                           self.table_both, self.lims, self.q2_zero, self.ang2_zero, q, reached, miss, limits_ok,
                           psi, angles, err, ori, redo)
        return q, reached, miss, limits_ok, psi, angles, err, ori, redo


def _c(a):
    """C-contiguous, writable float64: one array type for the kernel, so it compiles once (numba types read-only
    arrays, such as np.broadcast_to's views, separately)."""
    a = np.ascontiguousarray(a, float)
    return a if a.flags.writeable else a.copy()


def prepare(limb, g, orientations, swivel, reference, base):
    """Checked, base-frame, contiguous kernel inputs: (g, goal or None, oriented, swivel or None, ref or None)."""
    n = g.shape[0]
    rot = origin = None
    if base is not None:
        rot, origin = limb._to_base(base, n)
        g = np.einsum("nji,nj->ni", rot, g - origin)
    goal = None
    if orientations is not None:
        goal = rotations(orientations, n)
        if rot is not None:
            goal = np.swapaxes(rot, -1, -2) @ goal
        goal = _c(goal)
    ref = None
    if reference is not None:
        ref = points(reference, n, "reference positions")
        if rot is not None:
            ref = np.einsum("nji,nj->ni", rot, ref - origin)
        ref = _c(ref)
        swivel = None
    elif swivel is not None:
        swivel = _c(np.broadcast_to(np.asarray(swivel, float), (n,)))
    return _c(g), goal, orientations is not None, swivel, ref
