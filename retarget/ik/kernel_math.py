"""Scalar helpers of the compiled solver (:mod:`.kernel`): angle wrapping, Euler angles within limits, quaternions,
the rotation check. Each is the one compiled copy of a numpy function in :mod:`rig.rotation` (``wrap`` of
``wrap_angle``, ``quat_into`` of ``matrix_to_quat``, ``is_rotation`` of ``is_rotation``), held to it by
tests/retarget/test_ik_kernel_math.py.

Every function here is compiled without numba's reference counting (``_nrt=False``): they are called once or more
per target, and counting the references of the arrays they are handed costs two atomic operations an array a call,
which on a ~500 ns solve was a fifth of the time. They allocate nothing, so they need none of it.
"""
from __future__ import annotations

import math

import numba

TWO_PI = 2.0 * math.pi

jit = numba.njit(cache=True, nogil=True, _nrt=False)
jit_inline = numba.njit(cache=True, nogil=True, _nrt=False, inline="always")


@jit_inline
def mod2pi(x):
    """x % 2pi with Python's (and numpy's) result, bit for bit, without fmod where x is within two turns:
    fmod is exact, and so is x - 2pi for x in [2pi, 4pi) (Sterbenz); below zero Python adds one turn, rounded."""
    if x >= 0.0:
        if x < TWO_PI:
            return x + 0.0          # -0.0 -> +0.0, as numpy gives
        if x < 2.0 * TWO_PI:
            return x - TWO_PI
    elif x > -TWO_PI:
        return x + TWO_PI
    return x % TWO_PI


@jit
def wrap(x):
    """x wrapped into (-pi, pi], bit for bit as rig.rotation.wrap_angle."""
    r = math.pi - mod2pi(math.pi - x)
    # a hair above pi: the remainder of a tiny negative (pi - x) rounds to a whole turn and r to -pi
    return math.pi if r == -math.pi else r


@jit_inline
def _rel(x, p, lim, o):
    """(x - lower) mod 2pi of angle p: where x sits in its range (span lim[o + 7 + p])."""
    rel = x - lim[o + 4 + p]
    if lim[o + 13] != 0.0:      # lower limits in [-pi, pi) and x in [-pi, pi]: one turn at most
        return rel + TWO_PI if rel < 0 else rel + 0.0
    return mod2pi(rel)


@jit_inline
def _viol(x, p, lim, o):
    if lim[o + 10 + p] != 0.0:
        return 0.0
    span = lim[o + 7 + p]
    over = _rel(x, p, lim, o) - span
    return min(over, TWO_PI - span - over) if over > 0 else 0.0


@jit_inline
def _clip(x, p, lim, o):
    if lim[o + 10 + p] != 0.0:
        return x
    lo, span = lim[o + 4 + p], lim[o + 7 + p]
    rel = mod2pi(x - lo)
    over = rel - span
    if over > 0:
        rel = span if over < TWO_PI - span - over else 0.0
    return lo + rel


@jit
def euler_angles(m, lim, o, out):
    """Limits.best_angles of one matrix m (3, 3): angles into out (3,), returns the violation (0 inside).

    lim[o:o + 14] holds the joint's order (i, j, k), sign, lower (3), span (3), free (3) and wrapped-lower flag."""
    i, j, k, s = int(lim[o]), int(lim[o + 1]), int(lim[o + 2]), lim[o + 3]
    a = math.atan2(-s * m[j, k], m[k, k])
    b = math.asin(min(max(s * m[i, k], -1.0), 1.0))
    c = math.atan2(-s * m[i, j], m[i, i])
    v1 = _viol(a, 0, lim, o) + _viol(b, 1, lim, o) + _viol(c, 2, lim, o)
    if v1 > 0.0:
        # the twin triple, only where the principal one is outside (inside, the twin cannot do better)
        two0, two1, two2 = a + math.pi, math.pi - b, c + math.pi
        if two0 >= math.pi:
            two0 -= TWO_PI
        if two1 >= math.pi:
            two1 -= TWO_PI
        if two2 >= math.pi:
            two2 -= TWO_PI
        v2 = _viol(two0, 0, lim, o) + _viol(two1, 1, lim, o) + _viol(two2, 2, lim, o)
        if v2 < v1:
            a, b, c, v1 = two0, two1, two2, v2
    # clipped even when within (v1 == 0): an angle a rounding below its lower limit reads as inside, and the clip
    # puts it on the limit instead of a turn away
    out[0] = _clip(a, 0, lim, o)
    out[1] = _clip(b, 1, lim, o)
    out[2] = _clip(c, 2, lim, o)
    return v1


@jit
def quat_into(m, q, row, j):
    """Shepperd's method as rig.rotation.matrix_to_quat (w >= 0, unit), into q[row, j] (4,)."""
    m00, m11, m22 = m[0, 0], m[1, 1], m[2, 2]
    t0, t1, t2, t3 = m00 + m11 + m22, m00 - m11 - m22, m11 - m00 - m22, m22 - m00 - m11
    k, tk = 0, t0
    if t1 > tk:
        k, tk = 1, t1
    if t2 > tk:
        k, tk = 2, t2
    if t3 > tk:
        k, tk = 3, t3
    r = math.sqrt(max(1.0 + tk, 1e-300))
    inv = 0.5 / r
    d21, d02, d10 = m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]
    if k == 0:
        w, x, y, z = 0.5 * r, d21 * inv, d02 * inv, d10 * inv
    elif k == 1:
        w, x, y, z = d21 * inv, 0.5 * r, (m[0, 1] + m[1, 0]) * inv, (m[0, 2] + m[2, 0]) * inv
    elif k == 2:
        w, x, y, z = d02 * inv, (m[0, 1] + m[1, 0]) * inv, 0.5 * r, (m[1, 2] + m[2, 1]) * inv
    else:
        w, x, y, z = d10 * inv, (m[0, 2] + m[2, 0]) * inv, (m[1, 2] + m[2, 1]) * inv, 0.5 * r
    if w < 0:
        w, x, y, z = -w, -x, -y, -z
    nrm = 1.0 / math.sqrt(w * w + x * x + y * y + z * z)
    q[row, j, 0], q[row, j, 1], q[row, j, 2], q[row, j, 3] = w * nrm, x * nrm, y * nrm, z * nrm


@jit
def is_rotation(m, row):
    """rig.rotation.is_rotation of goal row ``row``: orthonormal to 1e-6 and determinant positive (NaN fails)."""
    for i in range(3):
        for j in range(3):
            d = m[row, 0, i] * m[row, 0, j] + m[row, 1, i] * m[row, 1, j] + m[row, 2, i] * m[row, 2, j]
            if not abs(d - (1.0 if i == j else 0.0)) <= 1e-6:
                return False
    det = (m[row, 0, 0] * (m[row, 1, 1] * m[row, 2, 2] - m[row, 1, 2] * m[row, 2, 1])
           - m[row, 0, 1] * (m[row, 1, 0] * m[row, 2, 2] - m[row, 1, 2] * m[row, 2, 0])
           + m[row, 0, 2] * (m[row, 1, 0] * m[row, 2, 1] - m[row, 1, 1] * m[row, 2, 0]))
    return det > 0
