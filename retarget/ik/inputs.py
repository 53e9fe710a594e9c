"""Checking and shaping what a solve is given: targets, orientations, aim points, reference positions.

Every problem is a :class:`~retarget.RetargetError` naming the argument and, for bad values, the first bad row.
"""
from __future__ import annotations

import numpy as np

from rig.rotation import is_rotation, quat_to_matrix

from ..errors import RetargetError


def _finite(a: np.ndarray, what: str) -> np.ndarray:
    bad = ~np.isfinite(a)
    if bad.any():
        row = int(np.argwhere(bad)[0, 0]) if a.ndim > 1 else 0
        raise RetargetError(f"{what} contain NaN or infinity (first at row {row})")
    return a


def targets(t) -> np.ndarray:
    """(N, 3) or (3,) positions in metres -> float array of the same shape."""
    try:
        t = np.asarray(t, float)
    except (TypeError, ValueError):
        raise RetargetError("targets must be numbers shaped (N, 3) or (3,)") from None
    if t.ndim not in (1, 2) or t.shape[-1] != 3:
        raise RetargetError(f"targets must be shaped (N, 3) or (3,), got {t.shape}")
    return _finite(t, "targets")


def points(p, n: int, what: str) -> np.ndarray:
    """(N, 3), (1, 3) or (3,) points -> (N, 3), one point broadcast to every target."""
    p = np.asarray(p, float)
    if p.shape[-1:] != (3,) or p.ndim > 2 or (p.ndim == 2 and p.shape[0] not in (1, n)):
        raise RetargetError(f"{what} must be shaped ({n}, 3) or (3,), got {p.shape}")
    p = _finite(p.reshape(-1, 3), what)
    return np.broadcast_to(p, (n, 3)) if p.shape[0] == 1 else p


def first_non_rotation(o: np.ndarray) -> int:
    """Index of the first of the matrices o (N, 3, 3) that is not a rotation (orthonormal to 1e-6, determinant
    positive), or -1 when all are."""
    if not len(o):
        return -1
    bad = ~is_rotation(o)
    return int(np.argmax(bad)) if bad.any() else -1


def not_rotation(what: str, row: int) -> RetargetError:
    return RetargetError(f"{what} must be rotation matrices (orthonormal, determinant +1); row {row} is not")


def rotations(o, n: int, what: str = "orientations", check: bool = True) -> np.ndarray:
    """(N, 3, 3) matrices or (N, 4) quaternions (w, x, y, z), or one of either -> (N, 3, 3).

    ``check=False`` leaves out the rotation test (shape and finiteness are still checked), for a caller that
    tests each row itself (the compiled kernel does) and explains a bad one with :func:`first_non_rotation`."""
    o = np.asarray(o, float)
    if o.shape[-1:] == (4,):
        _finite(o.reshape(-1, 4), what)
        if np.any(np.linalg.norm(o, axis=-1) < 1e-12):
            raise RetargetError(f"{what}: a zero quaternion is not a rotation")
        o = quat_to_matrix(o)
    if o.shape[-2:] != (3, 3):
        raise RetargetError(f"{what} must be (N, 3, 3) matrices or (N, 4) quaternions, got shape {o.shape}")
    o = _finite(o.reshape(-1, 3, 3), what)
    if check:
        bad = first_non_rotation(o)
        if bad >= 0:
            raise not_rotation(what, bad)
    if o.shape[0] == 1:
        return np.broadcast_to(o, (n, 3, 3))
    if o.shape[0] != n:
        raise RetargetError(f"{what}: {o.shape[0]} given for {n} targets")
    return o


def one_orientation(orientations):
    """The (3, 3) goal of a single-target fast path (from a (3, 3) matrix or a quaternion), or None when the
    general path must take (and explain) it."""
    o = np.asarray(orientations, float)
    if o.shape == (4,):
        if not (np.isfinite(o).all() and o @ o > 1e-24):
            return None
        o = quat_to_matrix(o)
    return o if o.shape == (3, 3) else None


def rotation_between(a, b) -> np.ndarray:
    """Smallest rotations (N, 3, 3) taking unit a (3,) onto unit b (N, 3)."""
    a = np.broadcast_to(a, b.shape)
    v = np.cross(a, b)
    c = np.einsum("ni,ni->n", a, b)
    k = np.zeros(b.shape + (3,))
    k[:, 0, 1], k[:, 0, 2], k[:, 1, 2] = -v[:, 2], v[:, 1], -v[:, 0]
    k[:, 1, 0], k[:, 2, 0], k[:, 2, 1] = v[:, 2], -v[:, 1], v[:, 0]
    opposite = c < -1.0 + 1e-12
    f = 1.0 / np.where(opposite, 1.0, 1.0 + c)
    r = np.eye(3) + k + (k @ k) * f[:, None, None]
    if opposite.any():  # half turn about any axis normal to a
        axis = np.cross(a[0], [1.0, 0, 0] if abs(a[0][0]) < 0.9 else [0, 1.0, 0])
        axis /= np.linalg.norm(axis)
        r[opposite] = 2.0 * np.outer(axis, axis) - np.eye(3)
    return r
