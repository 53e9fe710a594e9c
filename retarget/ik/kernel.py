"""The compiled solver: the numpy path's closed form and swivel rule, one target at a time in a numba loop.

numpy cannot go below ~2 us per target here (every stage is a few dozen whole-array passes over 3x3 families), and
plain Python cannot go below ~15 us per single solve; the same maths written out per target in numba costs a few
hundred nanoseconds. This module is a faithful port of :mod:`.srs` (reach, hinge, swivel families),
:mod:`.swivel` (limit functions, sorted tagged roots, runs of feasible arcs, free/requested/reference swivel) and
:meth:`.limb.Limb._finish` (Euler angles of both families, quaternions, errors, flags). The numpy path stays the
reference; rows that need its rarer machinery (no feasible swivel: the second hinge angle and the least-violation
search; an angle to clip onto a limit) are flagged ``redo`` here and solved there, so both backends give the same
answer row for row.

Everything the limits decide is handed over as flat arrays (:func:`pack`), so one compiled kernel serves every limb.
"""
from __future__ import annotations

import math

import numba
import numpy as np

from rig.rotation import matrix_to_quat

TWO_PI = 2.0 * math.pi
_EPS = 1e-12
_REPS = 1e-14          # swivel.py's root epsilon
_ARC = 1e-12
_SHIFT = 12.0
_NONE = 100.0

# geometry vector layout (pack's ``geo``)
_D1, _D2, _K0, _RHO, _PHI, _HLO, _HSPAN, _RMIN, _RMAX, _P, _F, _SIDE, _BEND, _REST = (
    0, 3, 6, 7, 8, 9, 10, 11, 12, 13, 16, 19, 20, 21)
_LIM1, _LIM2, _Q2, _ANG2, _W = 24, 38, 52, 56, 59


def pack(limb):
    """A Limb's constants as three flat arrays (few arguments: numba's call costs ~0.2 us per argument).

    ci int64   [E, E_root, table size, term rows (E, 2), term cols (E, 2), term counts (E,)] of the root's then the
               end's limit functions
    cf float64 [geometry (24,), root and end Euler limits (14,) each, position-only end quaternion (4,) and
               angles (3,), term weights (E, 2), constants (E,)]
    cb bool    [root sign table, both joints' sign table (root bits lowest)]
    """
    ch = limb.chain
    rest = ch.d1 + ch.d2
    nr = np.linalg.norm(rest)
    rest_dir = rest / nr if nr > _EPS else np.array([0.0, -1.0, 0.0])
    geo = np.concatenate([ch.d1, ch.d2, [ch.k0, ch.rho, ch.phi, ch.hinge_lower, ch.hinge_span, ch.reach_min,
                                         ch.reach_max], ch.projection, ch.fallback, [ch.side, ch._bend_sign],
                          rest_dir]).astype(np.float64)
    rows, cols, wts, cnt, const, owner = [], [], [], [], [], []
    tables = []
    for j, lim in enumerate((limb.root_limits, limb.end_limits)):
        fs = [] if lim.unlimited else lim._functions()
        for terms, c in fs:
            rr, cc, ww = [0, 0], [0, 0], [0.0, 0.0]
            for t, (r, col, w) in enumerate(terms):
                rr[t], cc[t], ww[t] = r, col, w
            rows.append(rr), cols.append(cc), wts.append(ww), cnt.append(len(terms)), const.append(c)
            owner.append(j)
        tables.append(np.asarray(lim.sign_table if fs else [True], dtype=np.bool_))
    e1 = int(sum(1 for o in owner if o == 0))
    # both joints' table, root bits lowest (swivel.joint_table)
    both = (tables[1][:, None] & tables[0][None, :]).ravel()
    lims = []
    for lim in (limb.root_limits, limb.end_limits):
        lims.append(np.concatenate([list(lim.ijk), [lim.s], lim.lower, lim.span, lim.free.astype(float),
                                    [float(lim._wrapped_lower)]]).astype(np.float64))
    ang2, _ = limb.end_limits.best_angles(limb.end_zero[None])
    e = len(cnt)
    ci = np.array([e, e1, len(tables[0])] + list(np.ravel(rows)) + list(np.ravel(cols)) + cnt, np.int64)
    cf = np.concatenate([geo, lims[0], lims[1], matrix_to_quat(limb.end_zero), ang2[0], np.ravel(wts),
                         const]).astype(np.float64)
    cb = np.concatenate([tables[0], both]).astype(np.bool_)
    return ci, cf, cb


@numba.njit(cache=True, nogil=True, inline="always")
def _mod(x):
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


@numba.njit(cache=True, nogil=True)
def _wrap(x):
    return _mod(x + math.pi) - math.pi


@numba.njit(cache=True, nogil=True, inline="always")
def _coeffs(k, ci, cf, a, b, c, out_a, out_b, out_c):
    """Limit function k of M(psi) = a + cos b + sin c into slot k of the coefficient arrays."""
    e = ci[0]
    va = 0.0
    vb = 0.0
    vc = 0.0
    for t in range(ci[3 + 4 * e + k]):
        r, cl, w = ci[3 + 2 * k + t], ci[3 + 2 * e + 2 * k + t], cf[_W + 2 * k + t]
        va += w * b[r, cl]
        vb += w * c[r, cl]
        vc += w * a[r, cl]
    out_a[k] = va
    out_b[k] = vb
    out_c[k] = vc + cf[_W + 2 * e + k]


@numba.njit(cache=True, nogil=True, inline="always")
def _key(fa, fb, fc, e, psi):
    c, s = math.cos(psi), math.sin(psi)
    key = 0
    for i in range(e):
        v = fa[i] * c
        v += fb[i] * s
        v += fc[i]
        if v > 0:
            key |= 1 << i
    return key


@numba.njit(cache=True, nogil=True)
def _choose(fa, fb, fc, e, table, toff, has_pref, pref, raw, bits, starts, ends, lengths, prefix, run):
    """swivel.choose_swivel for one row: (psi, feasible); psi meaningless when not feasible."""
    if e == 0:
        return (pref if has_pref else 0.0), True
    if has_pref and table[toff + _key(fa, fb, fc, e, pref)]:
        return pref, True
    nb = 1
    while (1 << nb) < e:   # bit_length(e - 1), at least 1
        nb += 1
    mask = (1 << nb) - 1
    # only the real roots are kept: numpy's stand-ins for missing ones sort last and make empty arcs that neither
    # break nor extend a run (and leave the last run sum as it is), so dropping them changes no result
    m = 0
    for i in range(e):
        r = math.sqrt(fa[i] * fa[i] + fb[i] * fb[i])
        ratio = -fc[i] / max(r, _REPS)
        if r <= _REPS or abs(ratio) > 1.0:
            continue
        w = math.acos(min(max(ratio, -1.0), 1.0))
        d = math.atan2(fb[i], fa[i]) + _SHIFT
        hi = d + w
        lo = d - w
        if hi > _SHIFT + math.pi:
            hi -= TWO_PI
        if lo < _SHIFT - math.pi:
            lo += TWO_PI
        raw[m] = hi
        bits[m] = (bits[m] & ~mask) | i
        raw[m + 1] = lo
        bits[m + 1] = (bits[m + 1] & ~mask) | i
        m += 2
    if m == 0:
        # one arc, the whole turn, read at psi = 0
        if table[toff + _key(fa, fb, fc, e, 0.0)]:
            return (pref if has_pref else 0.0), True
        return 0.0, False
    # insertion sort of the tagged bit patterns (positive floats sort as their bits)
    for i in range(1, m):
        x = bits[i]
        j = i - 1
        while j >= 0 and bits[j] > x:
            bits[j + 1] = bits[j]
            j -= 1
        bits[j + 1] = x
    for i in range(m):
        prefix[i] = 1 << (bits[i] & mask)     # the flip of each root, accumulated below
        bits[i] &= ~mask
    for i in range(m):
        raw[i] -= _SHIFT
    first = raw[0]
    if first > TWO_PI:
        first = -math.pi
    wrap_end = first + TWO_PI
    for i in range(m):
        starts[i] = min(raw[i], wrap_end)
    starts[0] = first
    for i in range(m - 1):
        ends[i] = starts[i + 1]
    ends[m - 1] = wrap_end
    ref = 0
    for i in range(m):
        lengths[i] = ends[i] - starts[i]
        if lengths[i] > lengths[ref]:
            ref = i
    key_ref = _key(fa, fb, fc, e, starts[ref] + 0.5 * lengths[ref])
    prefix[0] = 0
    for i in range(1, m):
        prefix[i] ^= prefix[i - 1]
    fix = key_ref ^ prefix[ref]
    whole = True
    cum = 0.0
    last_break = 0.0
    head = True
    for i in range(m):
        prefix[i] ^= fix
        real = lengths[i] > _ARC
        feas = table[toff + prefix[i]] and real
        breaker = real and not feas
        if breaker:
            whole = False
            head = False
        cum += lengths[i] * feas
        if breaker:
            last_break = max(last_break, cum)   # cum * breaker under the running maximum
        run[i] = cum - last_break
        prefix[i] = (1 if feas else 0) | (2 if head else 0)   # reused: feasible arc, before the first breaker
    tail = run[m - 1]
    best = 0
    for i in range(m):
        if prefix[i] & 2:
            run[i] += tail
        if not (prefix[i] & 1):
            run[i] = 0.0
        if run[i] > run[best]:
            best = i
    best_len = run[best]
    feasible = whole or best_len > 0
    if not feasible:
        return 0.0, False
    if not has_pref:
        if whole:
            return 0.0, True
        return _wrap(ends[best] - 0.5 * best_len), True
    if whole:
        return pref, True
    # nearest end of the feasible intervals (end - run, end)
    bd = np.inf
    bj = 0
    be = False
    for i in range(m):
        if run[i] > 0:
            ds = abs(_wrap(pref - (ends[i] - run[i])))
            de = abs(_wrap(pref - ends[i]))
            dm = min(ds, de)
            if dm < bd:
                bd, bj, be = dm, i, de < ds
    return _wrap(ends[bj] if be else ends[bj] - run[bj]), True


@numba.njit(cache=True, nogil=True)
def _angles(m, lim, o, out):
    """Limits.best_angles of one matrix: angles into out (3,), returns the violation (0 inside)."""
    i, j, k, s = int(lim[o]), int(lim[o + 1]), int(lim[o + 2]), lim[o + 3]
    a = math.atan2(-s * m[j, k], m[k, k])
    b = math.asin(min(max(s * m[i, k], -1.0), 1.0))
    c = math.atan2(-s * m[i, j], m[i, i])
    two0, two1, two2 = a + math.pi, math.pi - b, c + math.pi
    if two0 >= math.pi:
        two0 -= TWO_PI
    if two1 >= math.pi:
        two1 -= TWO_PI
    if two2 >= math.pi:
        two2 -= TWO_PI
    v1 = _viol(a, 0, lim, o) + _viol(b, 1, lim, o) + _viol(c, 2, lim, o)
    v2 = _viol(two0, 0, lim, o) + _viol(two1, 1, lim, o) + _viol(two2, 2, lim, o)
    if v2 < v1:
        a, b, c = two0, two1, two2
    out[0] = _clip(a, 0, lim, o)
    out[1] = _clip(b, 1, lim, o)
    out[2] = _clip(c, 2, lim, o)
    return min(v1, v2)


@numba.njit(cache=True, nogil=True, inline="always")
def _viol(x, p, lim, o):
    if lim[o + 10 + p] != 0.0:
        return 0.0
    lo, span = lim[o + 4 + p], lim[o + 7 + p]
    rel = x - lo
    if lim[o + 13] != 0.0:
        if rel < 0:
            rel += TWO_PI
    else:
        rel = _mod(rel)
    over = rel - span
    return min(over, TWO_PI - span - over) if over > 0 else 0.0


@numba.njit(cache=True, nogil=True, inline="always")
def _clip(x, p, lim, o):
    if lim[o + 10 + p] != 0.0:
        return x
    lo, span = lim[o + 4 + p], lim[o + 7 + p]
    rel = _mod(x - lo)
    over = rel - span
    if over > 0:
        rel = span if over < TWO_PI - span - over else 0.0
    return lo + rel


@numba.njit(cache=True, nogil=True)
def _quat(m, q):
    """Shepperd's method as rig.rotation.matrix_to_quat (w >= 0, unit)."""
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
    nrm = math.sqrt(w * w + x * x + y * y + z * z)
    q[0], q[1], q[2], q[3] = w / nrm, x / nrm, y / nrm, z / nrm


@numba.njit(cache=True, nogil=True)
def _is_rotation(m, row):
    """inputs.rotations' check of goal row ``row``: orthonormal to 1e-6 and determinant positive (NaN fails)."""
    for i in range(3):
        for j in range(3):
            d = m[row, 0, i] * m[row, 0, j] + m[row, 1, i] * m[row, 1, j] + m[row, 2, i] * m[row, 2, j]
            if not abs(d - (1.0 if i == j else 0.0)) <= 1e-6:
                return False
    det = (m[row, 0, 0] * (m[row, 1, 1] * m[row, 2, 2] - m[row, 1, 2] * m[row, 2, 1])
           - m[row, 0, 1] * (m[row, 1, 0] * m[row, 2, 2] - m[row, 1, 2] * m[row, 2, 0])
           + m[row, 0, 2] * (m[row, 1, 0] * m[row, 2, 1] - m[row, 1, 1] * m[row, 2, 0]))
    return det >= 0


@numba.njit(cache=True, nogil=True)
def solve_rows(g, goal, oriented, mode, pref, ref, ci, cf, cb, q, reached, miss, limits_ok, psi_out, angles, err, ori,
               redo):
    """Solve N targets g (N, 3), base frame.

    goal (N, 3, 3) end orientations, or (0, 3, 3) for position only; oriented: report the orientation error
    mode 0 free swivel, 1 requested swivel pref (N,), 2 reference middle-joint points ref (N, 3)
    ci, cf, cb: the limb's constants (:func:`pack`)
    Outputs as Limb.solve's (q (N, 3, 4), then SolveInfo's fields); redo (N,) marks rows left to the numpy path.
    """
    n = g.shape[0]
    has_goal = goal.shape[0] > 0
    geo = cf
    e_all, e1 = ci[0], ci[1]
    e = e_all if has_goal else e1
    toff = ci[2] if has_goal else 0
    raw = np.empty(2 * max(e_all, 1))
    bits = raw.view(np.int64)
    starts = np.empty_like(raw)
    ends = np.empty_like(raw)
    lengths = np.empty_like(raw)
    run = np.empty_like(raw)
    prefix = np.empty(raw.shape[0], np.int64)
    fa = np.empty(max(e_all, 1))
    fb = np.empty_like(fa)
    fc = np.empty_like(fa)
    A = np.empty((3, 3))
    B = np.empty((3, 3))
    C = np.empty((3, 3))
    EA = np.empty((3, 3))
    EB = np.empty((3, 3))
    EC = np.empty((3, 3))
    R1 = np.empty((3, 3))
    R2 = np.empty((3, 3))
    P = np.empty((3, 3))
    a0 = np.empty(3)
    b0 = np.empty(3)
    c0 = np.empty(3)
    nd = np.empty(3)
    u = np.empty(3)
    w = np.empty(3)
    ra = np.empty(3)
    rb = np.empty(3)
    rc = np.empty(3)
    gn = np.empty(3)
    gu = np.empty(3)
    gw = np.empty(3)
    ang = np.empty(3)
    side, bend = geo[_SIDE], geo[_BEND]
    rmin, rmax = geo[_RMIN], geo[_RMAX]
    rho, k0, phi, hlo, hspan = geo[_RHO], geo[_K0], geo[_PHI], geo[_HLO], geo[_HSPAN]
    for row in range(n):
        if has_goal and not _is_rotation(goal, row):
            redo[row] = True     # the numpy path's input check explains what is wrong with it
            continue
        gx, gy, gz = g[row, 0], g[row, 1], g[row, 2]
        dist = math.sqrt(gx * gx + gy * gy + gz * gz)
        if dist > _EPS:
            nd[0], nd[1], nd[2] = gx / dist, gy / dist, gz / dist
        else:
            nd[0], nd[1], nd[2] = geo[_REST], geo[_REST + 1], geo[_REST + 2]
        dc = min(max(dist, rmin), rmax)
        # hinge (SRSChain.hinge_angle, first root)
        if rho < _EPS:
            theta = min(max(0.0, hlo), hlo + hspan)
        else:
            cc = min(max((dc ** 2 - k0) / (2.0 * rho), -1.0), 1.0)
            wh = math.acos(cc)
            if hspan >= TWO_PI:
                theta = _wrap(phi + wh)
            else:
                r1 = _mod(phi + wh - hlo)
                r2 = _mod(phi - wh - hlo)
                o1 = max(r1 - hspan, 0.0)
                o1 = min(o1, TWO_PI - r1 if o1 > 0 else 0.0)
                o2 = max(r2 - hspan, 0.0)
                o2 = min(o2, TWO_PI - r2 if o2 > 0 else 0.0)
                r = r2 if o2 < o1 else r1
                if r > hspan:
                    r = hspan if r - hspan < TWO_PI - r else 0.0
                theta = hlo + r
        ct, st = math.cos(theta), math.sin(theta)
        # root family (SRSChain.root_family)
        p0 = geo[_D1] + geo[_D2]
        p1 = geo[_D1 + 1] + ct * geo[_D2 + 1] - st * geo[_D2 + 2]
        p2 = geo[_D1 + 2] + st * geo[_D2 + 1] + ct * geo[_D2 + 2]
        pn = math.sqrt(p0 * p0 + p1 * p1 + p2 * p2)
        a0[0], a0[1], a0[2] = p0 / pn, p1 / pn, p2 / pn
        kd = a0[0] * geo[_D1] + a0[1] * geo[_D1 + 1] + a0[2] * geo[_D1 + 2]
        o0, o1_, o2_ = geo[_D1] - kd * a0[0], geo[_D1 + 1] - kd * a0[1], geo[_D1 + 2] - kd * a0[2]
        on = math.sqrt(o0 * o0 + o1_ * o1_ + o2_ * o2_)
        if on > _EPS:
            b0[0], b0[1], b0[2] = o0 / on, o1_ / on, o2_ / on
        else:
            f = bend / max(math.hypot(a0[1], a0[2]), _EPS)
            b0[0], b0[1], b0[2] = 0.0, -a0[2] * f, a0[1] * f
        c0[0] = a0[1] * b0[2] - a0[2] * b0[1]
        c0[1] = a0[2] * b0[0] - a0[0] * b0[2]
        c0[2] = a0[0] * b0[1] - a0[1] * b0[0]
        # swivel basis: u from the projection axis, else from the fallback axis
        kf = nd[0] * geo[_F] + nd[1] * geo[_F + 1] + nd[2] * geo[_F + 2]
        x0, x1, x2 = geo[_F] - kf * nd[0], geo[_F + 1] - kf * nd[1], geo[_F + 2] - kf * nd[2]
        xn = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
        if xn > _EPS:
            uf0, uf1, uf2 = x0 / xn, x1 / xn, x2 / xn
        else:
            uf0, uf1, uf2 = geo[_F], geo[_F + 1], geo[_F + 2]
        kp = nd[0] * geo[_P] + nd[1] * geo[_P + 1] + nd[2] * geo[_P + 2]
        x0, x1, x2 = geo[_P] - kp * nd[0], geo[_P + 1] - kp * nd[1], geo[_P + 2] - kp * nd[2]
        xn = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
        if xn > _EPS:
            u[0], u[1], u[2] = x0 / xn, x1 / xn, x2 / xn
        else:
            u[0], u[1], u[2] = uf0, uf1, uf2
        # v = side (n x u), w = side v
        v0 = side * (nd[1] * u[2] - nd[2] * u[1])
        v1 = side * (nd[2] * u[0] - nd[0] * u[2])
        v2 = side * (nd[0] * u[1] - nd[1] * u[0])
        w[0], w[1], w[2] = side * v0, side * v1, side * v2
        for i in range(3):
            for jj in range(3):
                A[i, jj] = nd[i] * a0[jj]
                B[i, jj] = u[i] * b0[jj] + w[i] * c0[jj]
                C[i, jj] = side * (w[i] * b0[jj] - u[i] * c0[jj])
        for k in range(e1):
            _coeffs(k, ci, cf, A, B, C, fa, fb, fc)
        if has_goal:
            for x, out in ((a0, ra), (b0, rb), (c0, rc)):
                out[0] = x[0]
                out[1] = ct * x[1] + st * x[2]
                out[2] = ct * x[2] - st * x[1]
            for x, out in ((nd, gn), (u, gu), (w, gw)):
                for jj in range(3):
                    out[jj] = goal[row, 0, jj] * x[0] + goal[row, 1, jj] * x[1] + goal[row, 2, jj] * x[2]
            for i in range(3):
                for jj in range(3):
                    EA[i, jj] = ra[i] * gn[jj]
                    EB[i, jj] = rb[i] * gu[jj] + rc[i] * gw[jj]
                    EC[i, jj] = side * (rb[i] * gw[jj] - rc[i] * gu[jj])
            for k in range(e1, e_all):
                _coeffs(k, ci, cf, EA, EB, EC, fa, fb, fc)
        has_pref = mode != 0
        pr = 0.0
        if mode == 1:
            pr = _wrap(pref[row])
        elif mode == 2:
            pr = math.atan2(ref[row, 0] * v0 + ref[row, 1] * v1 + ref[row, 2] * v2,
                            ref[row, 0] * u[0] + ref[row, 1] * u[1] + ref[row, 2] * u[2])
            pr = _wrap(pr)
        psi, feasible = _choose(fa, fb, fc, e, cb, toff, has_pref, pr, raw, bits, starts, ends, lengths, prefix, run)
        if not feasible:
            redo[row] = True
            continue
        cp, sp = math.cos(psi), math.sin(psi)
        for i in range(3):
            for jj in range(3):
                R1[i, jj] = A[i, jj] + cp * B[i, jj] + sp * C[i, jj]
        v1v = _angles(R1, cf, _LIM1, ang)
        if v1v > 0:
            redo[row] = True
            continue
        angles[row, 0, 0], angles[row, 0, 1], angles[row, 0, 2] = ang[0], ang[1], ang[2]
        if has_goal:
            for i in range(3):
                for jj in range(3):
                    R2[i, jj] = EA[i, jj] + cp * EB[i, jj] + sp * EC[i, jj]
            if _angles(R2, cf, _LIM2, ang) > 0:
                redo[row] = True
                continue
            angles[row, 2, 0], angles[row, 2, 1], angles[row, 2, 2] = ang[0], ang[1], ang[2]
            _quat(R2, q[row, 2])
        else:
            for jj in range(3):
                angles[row, 2, jj] = cf[_ANG2 + jj]
                q[row, 2, jj] = cf[_Q2 + jj]
            q[row, 2, 3] = cf[_Q2 + 3]
        redo[row] = False
        _quat(R1, q[row, 0])
        q[row, 1, 0], q[row, 1, 1], q[row, 1, 2], q[row, 1, 3] = math.cos(0.5 * theta), math.sin(0.5 * theta), 0.0, 0.0
        angles[row, 1, 0], angles[row, 1, 1], angles[row, 1, 2] = theta, 0.0, 0.0
        limits_ok[row] = True
        psi_out[row] = psi
        ex = R1[0, 0] * p0 + R1[0, 1] * p1 + R1[0, 2] * p2 - gx
        ey = R1[1, 0] * p0 + R1[1, 1] * p1 + R1[1, 2] * p2 - gy
        ez = R1[2, 0] * p0 + R1[2, 1] * p1 + R1[2, 2] * p2 - gz
        err[row] = math.sqrt(ex * ex + ey * ey + ez * ez)
        if has_goal and oriented:
            # goal^T (R1 Rh R2): skew part and trace
            for i in range(3):
                P[i, 0] = R1[i, 0]
                P[i, 1] = ct * R1[i, 1] + st * R1[i, 2]
                P[i, 2] = ct * R1[i, 2] - st * R1[i, 1]
            for i in range(3):
                for jj in range(3):
                    A[i, jj] = P[i, 0] * R2[0, jj] + P[i, 1] * R2[1, jj] + P[i, 2] * R2[2, jj]
            for i in range(3):
                for jj in range(3):
                    B[i, jj] = goal[row, 0, i] * A[0, jj] + goal[row, 1, i] * A[1, jj] + goal[row, 2, i] * A[2, jj]
            sx, sy, sz = B[2, 1] - B[1, 2], B[0, 2] - B[2, 0], B[1, 0] - B[0, 1]
            ori[row] = math.atan2(math.sqrt(sx * sx + sy * sy + sz * sz), B[0, 0] + B[1, 1] + B[2, 2] - 1.0)
        else:
            ori[row] = 0.0
        reached[row] = (dist >= rmin - 1e-12) and (dist <= rmax + 1e-12)
        miss[row] = abs(dist - dc)
