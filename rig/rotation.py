"""Rotations, batch-first: quaternions (w, x, y, z), 3x3 matrices and Tait-Bryan Euler angles; angle wrapping and
the rotation-matrix check.

Every function takes arrays shaped ``(..., 4)``, ``(..., 3, 3)`` or ``(..., 3)`` and broadcasts over the leading
axes. Euler orders are strings of three distinct axes, read as scipy's ``Rotation.from_euler`` reads them:
uppercase is intrinsic, ``"ZYX"``: ``R = R_Z(a0) @ R_Y(a1) @ R_X(a2)`` (each turn about the axes as already
turned; how BVH reads its channels); lowercase is extrinsic, ``"zyx"``: the same axes fixed in the parent frame,
``R = R_X(a2) @ R_Y(a1) @ R_Z(a0)``, which is the intrinsic ``"XYZ"`` of the reversed angles. Mixed case is an
error. Angles are radians.
"""
from __future__ import annotations

import numpy as np

TWO_PI = 2.0 * np.pi
_AXIS = {"X": 0, "Y": 1, "Z": 2}


def euler_axes(order: str) -> tuple[tuple[int, int, int], bool]:
    """An Euler order -> (its axes (0, 1, 2) in the listed order, extrinsic). ValueError for anything but three
    distinct axes of XYZ all upper- (intrinsic) or all lowercase (extrinsic)."""
    o = order.upper() if isinstance(order, str) else ""
    if len(o) != 3 or set(o) - set(_AXIS) or len(set(o)) != 3 or order not in (o, o.lower()):
        raise ValueError(f"Euler order must be three distinct axes of XYZ, all uppercase (intrinsic) or all "
                         f"lowercase (extrinsic), got {order!r}")
    return (_AXIS[o[0]], _AXIS[o[1]], _AXIS[o[2]]), order == o.lower()


def _intrinsic(order: str) -> tuple[tuple[int, int, int], bool]:
    """The intrinsic axes that give ``order``'s rotations, and whether the angles must be reversed for them (an
    extrinsic order is the intrinsic one of its axes reversed, applied to the reversed angles)."""
    axes, extrinsic = euler_axes(order)
    return (axes[::-1], True) if extrinsic else (axes, False)


def wrap_angle(x):
    """Angles (...,) wrapped into (-pi, pi], radians: pi stays pi, as atan2 gives it."""
    r = np.pi - (np.pi - np.asarray(x, float)) % TWO_PI
    # a hair above pi: the remainder of a tiny negative (pi - x) rounds to a whole turn and r to -pi
    return np.where(r == -np.pi, np.pi, r)[()]


def is_rotation(m, tol: float = 1e-6) -> np.ndarray:
    """Matrices (..., 3, 3) -> (...,) True where orthonormal to ``tol`` (every entry of M^T M - I) with a
    positive determinant; NaN or infinity is never a rotation."""
    m = np.asarray(m, float)
    off = np.abs(np.einsum("...ki,...kj->...ij", m, m) - np.eye(3)).max(axis=(-2, -1))
    # the determinant written out: np.linalg.det's LAPACK call per 3x3 costs more than the arithmetic
    det = (m[..., 0, 0] * (m[..., 1, 1] * m[..., 2, 2] - m[..., 1, 2] * m[..., 2, 1])
           - m[..., 0, 1] * (m[..., 1, 0] * m[..., 2, 2] - m[..., 1, 2] * m[..., 2, 0])
           + m[..., 0, 2] * (m[..., 1, 0] * m[..., 2, 1] - m[..., 1, 1] * m[..., 2, 0]))
    return (off <= tol) & (det > 0)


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
    """Euler angles (..., 3) in ``order`` (uppercase intrinsic, lowercase extrinsic) -> rotation matrices
    (..., 3, 3)."""
    angles = np.asarray(angles, float)
    (a, b, c), rev = _intrinsic(order)
    if rev:
        angles = angles[..., ::-1]
    return axis_matrix(a, angles[..., 0]) @ axis_matrix(b, angles[..., 1]) @ axis_matrix(c, angles[..., 2])


def matrix_to_euler(m, order: str = "XYZ") -> np.ndarray:
    """Rotation matrices (..., 3, 3) -> Euler angles (..., 3) in ``order`` (uppercase intrinsic, lowercase
    extrinsic); the middle angle is in [-pi/2, pi/2]. At gimbal lock the angle of the turn applied first to a
    vector is set to zero (the last of an intrinsic triple, the first of an extrinsic one)."""
    (i, j, k), rev = _intrinsic(order)
    if rev:
        return _matrix_to_intrinsic(m, i, j, k)[..., ::-1]
    return _matrix_to_intrinsic(m, i, j, k)


def _matrix_to_intrinsic(m, i, j, k) -> np.ndarray:
    m = np.asarray(m, float)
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


def matrix_to_quat(m, out=None) -> np.ndarray:
    """Rotation matrices (..., 3, 3) -> unit quaternions (..., 4) with w >= 0; written into ``out`` (..., 4) when
    given (it may be a strided view, e.g. one joint's slot of (N, 3, 4)).

    Shepperd's method: each matrix uses the largest of w, x, y, z as the pivot, so 180-degree turns stay exact.
    Most rotations a body makes turn by less than ~120 degrees and have w as their pivot: every row is done in one
    straight pass over component arrays with w as the pivot, and only the rest are redone, gathered per pivot
    (fancy indexing costs more than the arithmetic)."""
    m = np.asarray(m, float)
    shape = m.shape[:-2]
    m = m.reshape(-1, 3, 3)
    flat = out is not None and out.ndim == 2
    q = out if flat else np.empty((len(m), 4))
    m00, m11, m22 = m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]
    t = m00 + m11 + m22
    r = np.sqrt(np.maximum(1.0 + t, 1e-300))  # = 4 |w| / 2
    inv = 0.5 / r
    w = 0.5 * r
    x = (m[:, 2, 1] - m[:, 1, 2]) * inv
    y = (m[:, 0, 2] - m[:, 2, 0]) * inv
    z = (m[:, 1, 0] - m[:, 0, 1]) * inv
    norm = np.sqrt(w * w + x * x + y * y + z * z)
    q[:, 0], q[:, 1], q[:, 2], q[:, 3] = w / norm, x / norm, y / norm, z / norm
    # w is the pivot where the trace beats every diagonal entry's x/y/z candidate (1 + t >= 1 + 2 m_ii - t)
    hard = np.flatnonzero((t < 2.0 * m00 - t) | (t < 2.0 * m11 - t) | (t < 2.0 * m22 - t))
    if len(hard):
        q[hard] = _other_pivots(m[hard])
    if flat:
        return q
    q = q.reshape(shape + (4,))
    if out is None:
        return q
    out[...] = q
    return out


def _other_pivots(m) -> np.ndarray:
    """matrix_to_quat of (N, 3, 3) matrices whose largest component is x, y or z."""
    m00, m11, m22 = m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]
    t = np.stack([m00 - m11 - m22, m11 - m00 - m22, m22 - m00 - m11], axis=-1)
    best = np.argmax(t, axis=-1)
    q = np.empty((len(m), 4))
    for k in range(3):
        sel = np.flatnonzero(best == k)
        if not len(sel):
            continue
        a = m[sel]
        r = np.sqrt(np.maximum(1.0 + t[sel, k], 1e-300))  # = 4 * |pivot component| / 2
        inv = 0.5 / r
        d21, d02, d10 = a[:, 2, 1] - a[:, 1, 2], a[:, 0, 2] - a[:, 2, 0], a[:, 1, 0] - a[:, 0, 1]
        s01, s02, s12 = a[:, 0, 1] + a[:, 1, 0], a[:, 0, 2] + a[:, 2, 0], a[:, 1, 2] + a[:, 2, 1]
        if k == 0:
            q[sel] = np.stack([d21 * inv, 0.5 * r, s01 * inv, s02 * inv], -1)
        elif k == 1:
            q[sel] = np.stack([d02 * inv, s01 * inv, 0.5 * r, s12 * inv], -1)
        else:
            q[sel] = np.stack([d10 * inv, s02 * inv, s12 * inv, 0.5 * r], -1)
    q *= np.where(q[:, :1] < 0, -1.0, 1.0)
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    return q


def axis_quat(axis: int, angle) -> np.ndarray:
    """Quaternions (..., 4) of turns about one coordinate axis (0, 1, 2) by ``angle`` (...,)."""
    half = 0.5 * np.asarray(angle, float)
    q = np.zeros(half.shape + (4,))
    q[..., 0] = np.cos(half)
    q[..., 1 + axis] = np.sin(half)
    return q


def quat_from_euler(angles, order: str = "XYZ") -> np.ndarray:
    """Euler angles (..., 3) in ``order`` (uppercase intrinsic, lowercase extrinsic) -> quaternions (..., 4), as a
    product of three axis turns, w >= 0."""
    angles = np.asarray(angles, float)
    (a, b, c), rev = _intrinsic(order)
    if rev:
        angles = angles[..., ::-1]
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
