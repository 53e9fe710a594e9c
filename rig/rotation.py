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
    """Rotation matrices (..., 3, 3) -> unit quaternions (..., 4) with w >= 0.

    Shepperd's method: each matrix uses the largest of w, x, y, z as the pivot, so 180-degree turns stay exact."""
    m = np.asarray(m, float)
    shape = m.shape[:-2]
    m = m.reshape(-1, 3, 3)
    m00, m11, m22 = m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]
    t = np.stack([m00 + m11 + m22, m00 - m11 - m22, m11 - m00 - m22, m22 - m00 - m11], axis=-1)
    best = np.argmax(t, axis=-1)
    q = np.empty((len(m), 4))
    for k in range(4):
        sel = np.flatnonzero(best == k)
        if not len(sel):
            continue
        a = m[sel]
        r = np.sqrt(np.maximum(1.0 + t[sel, k], 1e-300))  # = 4 * |pivot component| / 2
        inv = 0.5 / r
        d21, d02, d10 = a[:, 2, 1] - a[:, 1, 2], a[:, 0, 2] - a[:, 2, 0], a[:, 1, 0] - a[:, 0, 1]
        s01, s02, s12 = a[:, 0, 1] + a[:, 1, 0], a[:, 0, 2] + a[:, 2, 0], a[:, 1, 2] + a[:, 2, 1]
        if k == 0:
            q[sel] = np.stack([0.5 * r, d21 * inv, d02 * inv, d10 * inv], -1)
        elif k == 1:
            q[sel] = np.stack([d21 * inv, 0.5 * r, s01 * inv, s02 * inv], -1)
        elif k == 2:
            q[sel] = np.stack([d02 * inv, s01 * inv, 0.5 * r, s12 * inv], -1)
        else:
            q[sel] = np.stack([d10 * inv, s02 * inv, s12 * inv, 0.5 * r], -1)
    q *= np.where(q[:, :1] < 0, -1.0, 1.0)
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    return q.reshape(shape + (4,))


def axis_quat(axis: int, angle) -> np.ndarray:
    """Quaternions (..., 4) of turns about one coordinate axis (0, 1, 2) by ``angle`` (...,)."""
    half = 0.5 * np.asarray(angle, float)
    q = np.zeros(half.shape + (4,))
    q[..., 0] = np.cos(half)
    q[..., 1 + axis] = np.sin(half)
    return q


def quat_from_euler(angles, order: str = "XYZ") -> np.ndarray:
    """Intrinsic Euler angles (..., 3) -> quaternions (..., 4), as a product of three axis turns."""
    angles = np.asarray(angles, float)
    a, b, c = _order(order)
    q = quat_mul(quat_mul(axis_quat(a, angles[..., 0]), axis_quat(b, angles[..., 1])), axis_quat(c, angles[..., 2]))
    return np.where(q[..., :1] < 0, -q, q)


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


def quat_log(q) -> np.ndarray:
    """Unit quaternions (..., 4) -> rotation vectors (..., 3), axis times angle in [0, pi] (the shorter turn)."""
    q = quat_normalize(q)
    q = np.where(q[..., :1] < 0, -q, q)
    s = np.linalg.norm(q[..., 1:], axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(s, q[..., :1])
    # angle / sin(angle / 2) -> 2 as the turn vanishes; the series keeps it exact near zero
    k = np.where(s > 1e-8, angle / np.where(s > 1e-8, s, 1.0), 2.0 + s * s / 3.0)
    return k * q[..., 1:]


def quat_exp(v) -> np.ndarray:
    """Rotation vectors (..., 3), radians -> unit quaternions (..., 4); the inverse of :func:`quat_log`."""
    v = np.asarray(v, float)
    half = 0.5 * np.linalg.norm(v, axis=-1, keepdims=True)
    # sin(h) / (2 h) -> 1/2 as the turn vanishes
    k = np.where(half > 1e-8, np.sin(half) / np.where(half > 1e-8, 2.0 * half, 1.0), 0.5 - half * half / 12.0)
    return np.concatenate([np.cos(half), k * v], axis=-1)


def quat_angle(a, b) -> np.ndarray:
    """Geodesic angle (...,) in [0, pi] between rotations a and b (..., 4): the turn that takes one to the other."""
    d = np.abs(np.sum(quat_normalize(a) * quat_normalize(b), axis=-1))
    # atan2 of (|cross part|, |dot|) keeps precision near 0, where arccos of the dot loses half the digits
    c = np.linalg.norm(quat_mul(quat_conj(quat_normalize(a)), quat_normalize(b))[..., 1:], axis=-1)
    return 2.0 * np.arctan2(c, d)
