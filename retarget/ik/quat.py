"""Rotation matrices to quaternions for the solver's output, without the per-pivot fancy indexing.

rig.rotation.matrix_to_quat picks the pivot (the largest of w, x, y, z) per matrix and gathers each pivot's rows;
on a solve's output almost every matrix has w as its pivot (a joint turned by less than ~120 degrees), so here
those rows are done in one straight pass over (N,) component arrays and only the others go through rig's
function. Same convention: unit quaternions (w, x, y, z) with w >= 0.
"""
from __future__ import annotations

import numpy as np

from rig.rotation import matrix_to_quat


def to_quat(m, out=None) -> np.ndarray:
    """Rotation matrices (N, 3, 3) -> unit quaternions (N, 4), w >= 0; written into ``out`` (N, 4) when given
    (it may be a strided view, e.g. one joint's slot of (N, 3, 4))."""
    n = m.shape[0]
    q = np.empty((n, 4)) if out is None else out
    m00, m11, m22 = m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]
    t = m00 + m11 + m22
    # w is the pivot where the trace beats every diagonal entry's x/y/z candidate (1 + t >= 1 + 2 m_ii - t)
    easy = (t >= 2.0 * m00 - t) & (t >= 2.0 * m11 - t) & (t >= 2.0 * m22 - t)
    if np.count_nonzero(easy) < n // 2:   # mostly large turns: the general method on its own is cheaper
        q[:] = matrix_to_quat(m)
        return q
    r = np.sqrt(np.maximum(1.0 + t, 1e-300))
    inv = 0.5 / r
    w = 0.5 * r
    x = (m[:, 2, 1] - m[:, 1, 2]) * inv
    y = (m[:, 0, 2] - m[:, 2, 0]) * inv
    z = (m[:, 1, 0] - m[:, 0, 1]) * inv
    norm = np.sqrt(w * w + x * x + y * y + z * z)
    q[:, 0] = w / norm
    q[:, 1] = x / norm
    q[:, 2] = y / norm
    q[:, 3] = z / norm
    if not easy.all():
        hard = np.flatnonzero(~easy)
        q[hard] = matrix_to_quat(m[hard])
    return q
