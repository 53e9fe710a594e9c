"""The single-target fast path: the same closed form and swivel rule as the batch solver, in scalar math.

numpy spends about a microsecond on every call whatever the array size, and one batched solve makes a few hundred
calls, so one target through the batch path costs about a millisecond. Here every step is a handful of floats and
``math`` calls on Python tuples. Targets that need the least-violation search (no feasible swivel) or a clip onto a
limit, and the aim/reference/base options, go through the batch path instead, so results never differ in kind.
"""
from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * math.pi
_EPS = 1e-12
#: arcs shorter than this (rad) are rounding between coincident roots, not a change of feasibility
_ARC = 1e-12


class ScalarLimb:
    """Constants of a :class:`~.limb.Limb` laid out for scalar math."""

    def __init__(self, limb):
        ch = limb.chain
        self.d1 = tuple(float(x) for x in ch.d1)
        self.d2 = tuple(float(x) for x in ch.d2)
        self.k0, self.rho, self.phi = ch.k0, ch.rho, ch.phi
        self.hlo, self.hspan = ch.hinge_lower, ch.hinge_span
        self.rmin, self.rmax = ch.reach_min, ch.reach_max
        self.p = tuple(float(x) for x in ch.projection)
        self.f = tuple(float(x) for x in ch.fallback)
        self.side, self.bend = ch.side, ch._bend_sign
        rest = ch.d1 + ch.d2
        self.rest_dir = tuple(float(x) for x in rest / np.linalg.norm(rest))
        self.joints = [self._joint(limb.root_limits), self._joint(limb.end_limits)]
        t1, t2 = self.joints[0]["table"], self.joints[1]["table"]
        e1 = len(self.joints[0]["funcs"])
        # the sign table of both joints together: root bits low, end bits high
        self.both_table = [t1[key & ((1 << e1) - 1)] and t2[key >> e1] for key in range(len(t1) * len(t2))]
        self.end_zero = tuple(tuple(float(x) for x in row) for row in limb.end_zero)

    @staticmethod
    def _joint(lim):
        funcs = [([(int(r), int(c), float(w)) for r, c, w in terms], float(const)) for terms, const in lim._functions()]
        table = [bool(x) for x in lim.sign_table] if funcs else [True]
        i, j, k = lim.ijk
        return dict(funcs=funcs, table=table, ijk=(i, j, k), s=lim.s,
                    lower=tuple(float(x) for x in lim.lower),
                    span=tuple(float(x) for x in lim.span), free=tuple(bool(x) for x in lim.free),
                    unlimited=lim.unlimited)


def is_rotation(m, tol: float = 1e-6) -> bool:
    """A finite, orthonormal, right-handed 3x3 (nested lists): the check the batch path makes, in scalar math."""
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = m
    cols = ((a0, b0, c0), (a1, b1, c1), (a2, b2, c2))
    for i in range(3):
        for j in range(i, 3):
            d = cols[i][0] * cols[j][0] + cols[i][1] * cols[j][1] + cols[i][2] * cols[j][2] - (i == j)
            if not abs(d) <= tol:  # also False for NaN
                return False
    det = a0 * (b1 * c2 - b2 * c1) - a1 * (b0 * c2 - b2 * c0) + a2 * (b0 * c1 - b1 * c0)
    return det > 0


def _angles(m, jt):
    """Euler angles within limits (either family) of a 3x3 tuple matrix, or None when neither family is."""
    i, j, k = jt["ijk"]
    s = jt["s"]
    sb = s * m[i][k]
    sb = 1.0 if sb > 1.0 else -1.0 if sb < -1.0 else sb
    b = math.asin(sb)
    a = math.atan2(-s * m[j][k], m[k][k])
    c = math.atan2(-s * m[i][j], m[i][i])
    if jt["unlimited"]:
        return (a, b, c)
    lo, span, free = jt["lower"], jt["span"], jt["free"]
    pi = math.pi
    twin = (a + pi if a < 0 else a - pi, (pi - b) if b >= 0 else (-pi - b), c + pi if c < 0 else c - pi)
    for fam in ((a, b, c), twin):
        out = []
        for t in (0, 1, 2):
            x = fam[t]
            if free[t]:
                out.append(x)
                continue
            r = (x - lo[t]) % TWO_PI
            if r > span[t]:
                break
            # report angles the way the batch path does: within [lower, lower + 2pi)
            out.append(lo[t] + r)
        else:
            return tuple(out)
    return None


def _quat(m):
    """3x3 tuple rotation -> (w, x, y, z) with w >= 0 (Shepperd)."""
    t = m[0][0] + m[1][1] + m[2][2]
    if t > max(m[0][0], m[1][1], m[2][2]):
        r = math.sqrt(1.0 + t) * 0.5
        f = 0.25 / r
        q = (r, (m[2][1] - m[1][2]) * f, (m[0][2] - m[2][0]) * f, (m[1][0] - m[0][1]) * f)
    elif m[0][0] >= m[1][1] and m[0][0] >= m[2][2]:
        r = math.sqrt(max(1.0 + m[0][0] - m[1][1] - m[2][2], 0.0)) * 0.5
        f = 0.25 / r
        q = ((m[2][1] - m[1][2]) * f, r, (m[0][1] + m[1][0]) * f, (m[0][2] + m[2][0]) * f)
    elif m[1][1] >= m[2][2]:
        r = math.sqrt(max(1.0 - m[0][0] + m[1][1] - m[2][2], 0.0)) * 0.5
        f = 0.25 / r
        q = ((m[0][2] - m[2][0]) * f, (m[0][1] + m[1][0]) * f, r, (m[1][2] + m[2][1]) * f)
    else:
        r = math.sqrt(max(1.0 - m[0][0] - m[1][1] + m[2][2], 0.0)) * 0.5
        f = 0.25 / r
        q = ((m[1][0] - m[0][1]) * f, (m[0][2] + m[2][0]) * f, (m[1][2] + m[2][1]) * f, r)
    if q[0] < 0:
        q = (-q[0], -q[1], -q[2], -q[3])
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def _ptg(x, ct, st, g):
    """(X R_x(theta))^T G for row-tuple matrices X, G: entry (r, c) = column r of X R_x dotted with column c of G."""
    (x00, x01, x02), (x10, x11, x12), (x20, x21, x22) = x
    (g00, g01, g02), (g10, g11, g12), (g20, g21, g22) = g
    cols = ((x00, x10, x20), (ct * x01 + st * x02, ct * x11 + st * x12, ct * x21 + st * x22),
            (ct * x02 - st * x01, ct * x12 - st * x11, ct * x22 - st * x21))
    return [(p0 * g00 + p1 * g10 + p2 * g20, p0 * g01 + p1 * g11 + p2 * g21, p0 * g02 + p1 * g12 + p2 * g22)
            for p0, p1, p2 in cols]


def _key(funcs, psi):
    c, s = math.cos(psi), math.sin(psi)
    key, bit = 0, 1
    for f0, fc, fs in funcs:
        if f0 + fc * c + fs * s > 0.0:
            key |= bit
        bit <<= 1
    return key


def solve_one(sl: ScalarLimb, g, goal, swivel):
    """One target (3,) and optional goal rotation (3, 3) (base frame) -> (q (3, 4), info tuple), or None when
    the target needs the batch path (no feasible swivel, or an angle to clip onto a limit)."""
    gx, gy, gz = float(g[0]), float(g[1]), float(g[2])
    dist = math.sqrt(gx * gx + gy * gy + gz * gz)
    if dist > _EPS:
        n = (gx / dist, gy / dist, gz / dist)
    else:
        n = sl.rest_dir
    dc = sl.rmin if dist < sl.rmin else sl.rmax if dist > sl.rmax else dist
    # hinge
    if sl.rho < _EPS:
        theta = min(max(0.0, sl.hlo), sl.hlo + sl.hspan)
    else:
        cc = (dc * dc - sl.k0) / (2.0 * sl.rho)
        w = math.acos(1.0 if cc > 1.0 else -1.0 if cc < -1.0 else cc)
        if sl.hspan >= TWO_PI:
            theta = (sl.phi + w + math.pi) % TWO_PI - math.pi
        else:
            best = None
            for cand in (sl.phi + w, sl.phi - w):
                r = (cand - sl.hlo) % TWO_PI
                o = 0.0 if r <= sl.hspan else min(r - sl.hspan, TWO_PI - r)
                if best is None or o < best[0]:
                    best = (o, r)
            r = best[1]
            if r > sl.hspan:
                r = sl.hspan if r - sl.hspan < TWO_PI - r else 0.0
            theta = sl.hlo + r
    ct, st = math.cos(theta), math.sin(theta)
    d1, d2 = sl.d1, sl.d2
    p0 = (d1[0] + d2[0], d1[1] + ct * d2[1] - st * d2[2], d1[2] + st * d2[1] + ct * d2[2])
    pn = math.sqrt(p0[0] * p0[0] + p0[1] * p0[1] + p0[2] * p0[2])
    a0 = (p0[0] / pn, p0[1] / pn, p0[2] / pn)
    k = a0[0] * d1[0] + a0[1] * d1[1] + a0[2] * d1[2]
    b0 = (d1[0] - k * a0[0], d1[1] - k * a0[1], d1[2] - k * a0[2])
    bn = math.sqrt(b0[0] * b0[0] + b0[1] * b0[1] + b0[2] * b0[2])
    if bn > _EPS:
        b0 = (b0[0] / bn, b0[1] / bn, b0[2] / bn)
    else:  # straight limb: the side the hinge bends to, e_x x a0
        b0 = (0.0, -a0[2] * sl.bend, a0[1] * sl.bend)
        bn = math.sqrt(b0[1] * b0[1] + b0[2] * b0[2])
        b0 = (0.0, b0[1] / bn, b0[2] / bn)
    c0 = (a0[1] * b0[2] - a0[2] * b0[1], a0[2] * b0[0] - a0[0] * b0[2], a0[0] * b0[1] - a0[1] * b0[0])
    u = None
    for ax in (sl.p, sl.f):
        k = n[0] * ax[0] + n[1] * ax[1] + n[2] * ax[2]
        uu = (ax[0] - k * n[0], ax[1] - k * n[1], ax[2] - k * n[2])
        un = math.sqrt(uu[0] * uu[0] + uu[1] * uu[1] + uu[2] * uu[2])
        if un > _EPS:
            u = (uu[0] / un, uu[1] / un, uu[2] / un)
            break
    wv = (n[1] * u[2] - n[2] * u[1], n[2] * u[0] - n[0] * u[2], n[0] * u[1] - n[1] * u[0])
    # R0 = [n u w] [a0 b0 c0]^T, written out: numpy-free and loop-free is what makes this path fast
    n0, n1, n2 = n
    u0, u1, u2 = u
    w0, w1, w2 = wv
    a00, a01, a02 = a0
    b00, b01, b02 = b0
    c00, c01, c02 = c0
    r0 = ((n0 * a00 + u0 * b00 + w0 * c00, n0 * a01 + u0 * b01 + w0 * c01, n0 * a02 + u0 * b02 + w0 * c02),
          (n1 * a00 + u1 * b00 + w1 * c00, n1 * a01 + u1 * b01 + w1 * c01, n1 * a02 + u1 * b02 + w1 * c02),
          (n2 * a00 + u2 * b00 + w2 * c00, n2 * a01 + u2 * b01 + w2 * c01, n2 * a02 + u2 * b02 + w2 * c02))
    x0, x1, x2 = r0
    # n^T R0 = a0 (R0 maps a0 onto n), and side * [n]x R0: the sin(psi) part of R1(psi)
    nr = a0
    s = sl.side
    C = ((s * (n1 * x2[0] - n2 * x1[0]), s * (n1 * x2[1] - n2 * x1[1]), s * (n1 * x2[2] - n2 * x1[2])),
         (s * (n2 * x0[0] - n0 * x2[0]), s * (n2 * x0[1] - n0 * x2[1]), s * (n2 * x0[2] - n0 * x2[2])),
         (s * (n0 * x1[0] - n1 * x0[0]), s * (n0 * x1[1] - n1 * x0[1]), s * (n0 * x1[2] - n1 * x0[2])))
    if goal is not None:
        # the end's rotation R2(psi) = (R1(psi) Rh)^T G = (1 - cos) EA + cos ER + sin EC, with
        # EA = (n a0^T Rh)^T G (rank one), ER = (R0 Rh)^T G, EC = (C Rh)^T G
        ha = (a00, ct * a01 + st * a02, ct * a02 - st * a01)
        gn = [n0 * goal[0][c] + n1 * goal[1][c] + n2 * goal[2][c] for c in range(3)]
        EA = [(h * gn[0], h * gn[1], h * gn[2]) for h in ha]
        ER = _ptg(r0, ct, st, goal)
        EC = _ptg(C, ct, st, goal)

    root, end = sl.joints
    funcs = []
    # the root's limit functions, from the entries they read: A = n n^T R0, B = R0 - A
    for terms, const in root["funcs"]:
        f0 = fc = fs = 0.0
        for r, c, w in terms:
            a = n[r] * nr[c]
            f0 += w * a
            fc += w * (r0[r][c] - a)
            fs += w * C[r][c]
        funcs.append((f0 + const, fc, fs))
    table = root["table"]
    if goal is not None:
        for terms, const in end["funcs"]:
            f0 = fc = fs = 0.0
            for r, c, w in terms:
                a = EA[r][c]
                f0 += w * a
                fc += w * (ER[r][c] - a)
                fs += w * EC[r][c]
            funcs.append((f0 + const, fc, fs))
        table = sl.both_table
    psi = _pick(funcs, table, swivel)
    if psi is None:
        return None
    cp, sp = math.cos(psi), math.sin(psi)
    k0, k1, k2 = (1.0 - cp) * n0, (1.0 - cp) * n1, (1.0 - cp) * n2
    c0_, c1_, c2_ = C
    R1 = ((k0 * a00 + cp * x0[0] + sp * c0_[0], k0 * a01 + cp * x0[1] + sp * c0_[1],
           k0 * a02 + cp * x0[2] + sp * c0_[2]),
          (k1 * a00 + cp * x1[0] + sp * c1_[0], k1 * a01 + cp * x1[1] + sp * c1_[1],
           k1 * a02 + cp * x1[2] + sp * c1_[2]),
          (k2 * a00 + cp * x2[0] + sp * c2_[0], k2 * a01 + cp * x2[1] + sp * c2_[1],
           k2 * a02 + cp * x2[2] + sp * c2_[2]))
    if goal is not None:
        k = 1.0 - cp
        R2 = [(k * ea[0] + cp * er[0] + sp * ec[0], k * ea[1] + cp * er[1] + sp * ec[1],
               k * ea[2] + cp * er[2] + sp * ec[2]) for ea, er, ec in zip(EA, ER, EC)]
    else:
        R2 = sl.end_zero
    ang1 = _angles(R1, root)
    ang2 = _angles(R2, end)
    if ang1 is None or ang2 is None:
        return None
    q = (_quat(R1), (math.cos(0.5 * theta), math.sin(0.5 * theta), 0.0, 0.0), _quat(R2))
    ex = R1[0][0] * p0[0] + R1[0][1] * p0[1] + R1[0][2] * p0[2] - gx
    ey = R1[1][0] * p0[0] + R1[1][1] * p0[1] + R1[1][2] * p0[2] - gy
    ez = R1[2][0] * p0[0] + R1[2][1] * p0[1] + R1[2][2] * p0[2] - gz
    ori = 0.0
    if goal is not None:
        # end rotation R1 Rh R2 against the goal: the angle of goal^T (R1 Rh) R2
        P = [(R1[i][0], ct * R1[i][1] + st * R1[i][2], ct * R1[i][2] - st * R1[i][1]) for i in range(3)]
        M = [(p[0] * R2[0][0] + p[1] * R2[1][0] + p[2] * R2[2][0], p[0] * R2[0][1] + p[1] * R2[1][1] + p[2] * R2[2][1],
              p[0] * R2[0][2] + p[1] * R2[1][2] + p[2] * R2[2][2]) for p in P]
        g0, g1, g2 = goal

        def rel(i, j):
            return g0[i] * M[0][j] + g1[i] * M[1][j] + g2[i] * M[2][j]
        sx, sy, sz = rel(2, 1) - rel(1, 2), rel(0, 2) - rel(2, 0), rel(1, 0) - rel(0, 1)
        ori = math.atan2(math.sqrt(sx * sx + sy * sy + sz * sz), rel(0, 0) + rel(1, 1) + rel(2, 2) - 1.0)
    reached = sl.rmin - 1e-12 <= dist <= sl.rmax + 1e-12
    angles = (ang1, (theta, 0.0, 0.0), ang2)
    return q, (reached, abs(dist - dc), True, psi, angles, math.sqrt(ex * ex + ey * ey + ez * ez), ori)


def _pick(funcs, table, swivel):
    """The swivel rule of :func:`.swivel.choose_swivel` for one target; None when nothing is feasible."""
    roots = []
    bit = 1
    hypot, atan2, acos, pi = math.hypot, math.atan2, math.acos, math.pi
    for f0, fc, fs in funcs:
        r = hypot(fc, fs)
        if r > 1e-14 and -r <= f0 <= r:
            d = atan2(fs, fc)
            w = acos(-f0 / r)
            # d in [-pi, pi], w in [0, pi]: d + w can only pass pi, d - w only -pi
            x = d + w
            roots.append((x - TWO_PI if x > pi else x, bit))
            x = d - w
            roots.append((x + TWO_PI if x < -pi else x, bit))
        bit <<= 1
    if swivel is not None:
        req = (float(swivel) + math.pi) % TWO_PI - math.pi
        if table[_key(funcs, req)]:
            return req
    if not roots:
        return (0.0 if swivel is None else req) if table[_key(funcs, 0.0)] else None
    roots.sort()
    m = len(roots)
    starts = [r[0] for r in roots]
    lengths = [b - a for a, b in zip(starts, starts[1:])]
    lengths.append(starts[0] + TWO_PI - starts[-1])
    ref = lengths.index(max(lengths))
    key_ref = _key(funcs, starts[ref] + 0.5 * lengths[ref])
    prefix, acc = [0], 0
    for r in roots[1:]:
        acc ^= r[1]
        prefix.append(acc)
    base = key_ref ^ prefix[ref]
    # arcs below _ARC (coincident roots, e.g. the two limits of a half-turn range) neither break nor extend a run
    feas = [table[p ^ base] if ln > _ARC else None for p, ln in zip(prefix, lengths)]
    if False not in feas:
        return 0.0 if swivel is None else req
    # runs of feasible arcs around the circle, starting after an infeasible one
    k = feas.index(False) + 1
    runs, cur_start, cur_len = [], None, 0.0
    for f, st, ln in zip(feas[k:] + feas[:k], starts[k:] + starts[:k], lengths[k:] + lengths[:k]):
        if f is None:
            continue
        if f:
            if cur_start is None:
                cur_start, cur_len = st, 0.0
            cur_len += ln
        elif cur_start is not None:
            runs.append((cur_start, cur_len))
            cur_start = None
    if cur_start is not None:
        runs.append((cur_start, cur_len))
    runs = [r for r in runs if r[1] > 0]
    if not runs:
        return None
    if swivel is None:
        st, ln = max(runs, key=lambda r: r[1])
        x = st + 0.5 * ln
        return (x + math.pi) % TWO_PI - math.pi
    best = None
    for st, ln in runs:
        for edge in (st, st + ln):
            d = abs((req - edge + math.pi) % TWO_PI - math.pi)
            if best is None or d < best[0]:
                best = (d, edge)
    return (best[1] + math.pi) % TWO_PI - math.pi
