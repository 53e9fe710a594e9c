"""Rotations, batch-first: quaternions (w, x, y, z), 3x3 matrices and intrinsic Tait-Bryan Euler angles.

Every function takes arrays shaped ``(..., 4)``, ``(..., 3, 3)`` or ``(..., 3)`` and broadcasts over the leading
axes. Euler orders are strings of three distinct axes such as ``"ZYX"``: the angles are applied as intrinsic
rotations in the listed order, ``R = R_Z(a0) @ R_Y(a1) @ R_X(a2)``, which is how BVH reads its channels.
Angles are radians.
"""
from __future__ import annotations

import numpy as np

_AXIS = {"X": 0, "Y": 1, "Z": 2}


def _order(order: str) -> tuple[int, int, int]:
    o = order.upper()
    if len(o) != 3 or set(o) - set(_AXIS) or len(set(o)) != 3:
        raise ValueError(f"Euler order must be three distinct axes of XYZ, got {order!r}")
    return _AXIS[o[0]], _AXIS[o[1]], _AXIS[o[2]]


def axis_matrix(axis: int, angle) -> np.ndarray:
    """Rotation matrices about one coordinate axis (0, 1, 2) by ``angle`` (...,) -> (..., 3, 3)."""
    angle = np.asarray(angle, float)
    c, s = np.cos(angle), np.sin(angle)
    m = np.zeros(angle.shape + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    m[..., axis, axis] = 1.0
    m[..., i, i] = c
    m[..., j, j] = c
    m[..., i, j] = -s
    m[..., j, i] = s
    return m


def euler_to_matrix(angles, order: str = "XYZ") -> np.ndarray:
    """Intrinsic Euler angles (..., 3) in ``order`` -> rotation matrices (..., 3, 3)."""
    angles = np.asarray(angles, float)
    a, b, c = _order(order)
    return axis_matrix(a, angles[..., 0]) @ axis_matrix(b, angles[..., 1]) @ axis_matrix(c, angles[..., 2])


def matrix_to_euler(m, order: str = "XYZ") -> np.ndarray:
    """Rotation matrices (..., 3, 3) -> intrinsic Euler angles (..., 3) in ``order``; the middle angle is in
    [-pi/2, pi/2]. At gimbal lock the last angle is set to zero."""
    m = np.asarray(m, float)
    i, j, k = _order(order)
    s = 1.0 if (i, j, k) in ((0, 1, 2), (1, 2, 0), (2, 0, 1)) else -1.0
    sb = np.clip(s * m[..., i, k], -1.0, 1.0)
    cb = np.hypot(m[..., i, i], m[..., i, j])
    b = np.arctan2(sb, cb)
    lock = cb < 1e-9
    a = np.where(lock, np.arctan2(s * m[..., k, j], m[..., j, j]), np.arctan2(-s * m[..., j, k], m[..., k, k]))
    c = np.where(lock, 0.0, np.arctan2(-s * m[..., i, j], m[..., i, i]))
    return np.stack([a, b, c], axis=-1)


def quat_normalize(q) -> np.ndarray:
    q = np.asarray(q, float)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def quat_identity(*shape: int) -> np.ndarray:
    """Identity quaternions shaped (*shape, 4)."""
    q = np.zeros(shape + (4,))
    q[..., 0] = 1.0
    return q


def quat_mul(a, b) -> np.ndarray:
    """Hamilton product a * b (apply b, then a)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def quat_conj(q) -> np.ndarray:
    q = np.array(q, float)
    q[..., 1:] *= -1.0
    return q


def quat_from_axis_angle(axis, angle) -> np.ndarray:
    """Unit axis (..., 3) and angle (...,) in radians -> quaternions (..., 4)."""
    axis = np.asarray(axis, float)
    axis = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    half = 0.5 * np.asarray(angle, float)[..., None]
    return np.concatenate([np.cos(half), np.sin(half) * axis], axis=-1)


def quat_to_axis_angle(q) -> tuple[np.ndarray, np.ndarray]:
    """Quaternions (..., 4) -> (unit axis (..., 3), angle (...,) in [0, pi]); identity gives axis +Y."""
    q = quat_normalize(q)
    q = np.where(q[..., :1] < 0, -q, q)
    s = np.linalg.norm(q[..., 1:], axis=-1)
    angle = 2.0 * np.arctan2(s, q[..., 0])
    safe = s > 1e-12
    axis = np.where(safe[..., None], q[..., 1:] / np.where(safe, s, 1.0)[..., None], [0.0, 1.0, 0.0])
    return axis, angle


def quat_to_matrix(q) -> np.ndarray:
    """Quaternions (..., 4) -> rotation matrices (..., 3, 3). Non-unit input is normalised."""
    w, x, y, z = np.moveaxis(quat_normalize(q), -1, 0)
    m = np.empty(w.shape + (3, 3))
    m[..., 0, 0] = 1 - 2 * (y * y + z * z)
    m[..., 0, 1] = 2 * (x * y - w * z)
    m[..., 0, 2] = 2 * (x * z + w * y)
    m[..., 1, 0] = 2 * (x * y + w * z)
    m[..., 1, 1] = 1 - 2 * (x * x + z * z)
    m[..., 1, 2] = 2 * (y * z - w * x)
    m[..., 2, 0] = 2 * (x * z - w * y)
    m[..., 2, 1] = 2 * (y * z + w * x)
    m[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return m


def matrix_to_quat(m) -> np.ndarray:
    """Rotation matrices (..., 3, 3) -> unit quaternions (..., 4) with w >= 0 (Shepperd's method, branch-free)."""
    m = np.asarray(m, float)
    t = np.stack([1 + m[..., 0, 0] + m[..., 1, 1] + m[..., 2, 2],
                  1 + m[..., 0, 0] - m[..., 1, 1] - m[..., 2, 2],
                  1 - m[..., 0, 0] + m[..., 1, 1] - m[..., 2, 2],
                  1 - m[..., 0, 0] - m[..., 1, 1] + m[..., 2, 2]], axis=-1)
    best = np.argmax(t, axis=-1)
    r = 0.5 * np.sqrt(np.maximum(np.take_along_axis(t, best[..., None], -1)[..., 0], 1e-300))
    inv = 0.25 / r
    cands = np.stack([
        np.stack([r, (m[..., 2, 1] - m[..., 1, 2]) * inv, (m[..., 0, 2] - m[..., 2, 0]) * inv,
                  (m[..., 1, 0] - m[..., 0, 1]) * inv], -1),
        np.stack([(m[..., 2, 1] - m[..., 1, 2]) * inv, r, (m[..., 0, 1] + m[..., 1, 0]) * inv,
                  (m[..., 0, 2] + m[..., 2, 0]) * inv], -1),
        np.stack([(m[..., 0, 2] - m[..., 2, 0]) * inv, (m[..., 0, 1] + m[..., 1, 0]) * inv, r,
                  (m[..., 1, 2] + m[..., 2, 1]) * inv], -1),
        np.stack([(m[..., 1, 0] - m[..., 0, 1]) * inv, (m[..., 0, 2] + m[..., 2, 0]) * inv,
                  (m[..., 1, 2] + m[..., 2, 1]) * inv, r], -1),
    ], axis=-2)
    q = np.take_along_axis(cands, best[..., None, None], -2)[..., 0, :]
    q = np.where(q[..., :1] < 0, -q, q)
    return quat_normalize(q)


def quat_from_euler(angles, order: str = "XYZ") -> np.ndarray:
    return matrix_to_quat(euler_to_matrix(angles, order))


def quat_to_euler(q, order: str = "XYZ") -> np.ndarray:
    return matrix_to_euler(quat_to_matrix(q), order)


def quat_rotate(q, v) -> np.ndarray:
    """Rotate vectors (..., 3) by quaternions (..., 4)."""
    q = quat_normalize(q)
    w, u = q[..., :1], q[..., 1:]
    v = np.asarray(v, float)
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def quat_slerp(a, b, t) -> np.ndarray:
    """Spherical linear interpolation from a (t=0) to b (t=1) along the shorter arc; t broadcasts as (...,)."""
    a, b = quat_normalize(a), quat_normalize(b)
    t = np.asarray(t, float)[..., None]
    d = np.sum(a * b, axis=-1, keepdims=True)
    b = np.where(d < 0, -b, b)
    d = np.abs(d)
    theta = np.arccos(np.clip(d, -1.0, 1.0))
    sin = np.sin(theta)
    near = sin < 1e-8
    wa = np.where(near, 1.0 - t, np.sin((1.0 - t) * theta) / np.where(near, 1.0, sin))
    wb = np.where(near, t, np.sin(t * theta) / np.where(near, 1.0, sin))
    return quat_normalize(wa * a + wb * b)
