"""The numpy backend's single-target fast path: the same closed form and swivel rule as the batch solver, in
scalar math (the numba backend sends single targets to its kernel instead).

numpy spends about a microsecond on every call whatever the array size, and one batched solve makes a few hundred
calls, so one target through the batch path costs about a millisecond. Here every step is a handful of floats and
``math`` calls on Python floats. Targets that need the least-violation search (no feasible swivel) or a clip onto a
limit, and the aim/reference/base options, go through the batch path instead, so results never differ in kind.

The limit functions' coefficients are sums of a few products of the target's frames whose pattern (which matrix
entries, which weights) is fixed by the limb's limits; :class:`ScalarLimb` writes them out once as Python source
(:func:`_root_source`, :func:`_end_source`), so a solve evaluates only the entries its limits read, with no loops.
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
        self.root_coeffs = _compile(_root_source(self.joints[0]["funcs"], self.side))
        self.end_coeffs = _compile(_end_source(self.joints[1]["funcs"], self.side))
        self.limits = [jt["limits"] for jt in self.joints]
        # position only: the end's rotation is the same for every target
        self.end_zero_angles = _angles(self.end_zero, self.limits[1])
        self.end_zero_quat = _quat(self.end_zero)

    @staticmethod
    def _joint(lim):
        funcs = [([(int(r), int(c), float(w)) for r, c, w in terms], float(const)) for terms, const in lim._functions()]
        table = [bool(x) for x in lim.sign_table] if funcs else [True]
        i, j, k = lim.ijk
        limits = (i, j, k, float(lim.s), tuple(float(x) for x in lim.lower), tuple(float(x) for x in lim.span),
                  tuple(bool(x) for x in lim.free), bool(lim.unlimited))
        return dict(funcs=funcs, table=table, limits=limits)


def _compile(src):
    scope = {}
    exec(compile(src, "<retarget.ik.fast limit functions>", "exec"), scope)  # noqa: S102 - our own generated source
    return scope["coeffs"]


def _root_source(funcs, side):
    """Source of ``coeffs(n, a0, b0, c0, u, w)`` (18 floats) -> [(f0, fc, fs)]: the root's limit functions of
    R1(psi) = A + cos B + sin C with A = n a0^T, B = u b0^T + w c0^T, C = side (w b0^T - u c0^T)."""
    body, out = [], []
    used = sorted({(r, c) for terms, _ in funcs for r, c, _ in terms})
    for r, c in used:
        body += [f"    A{r}{c} = n{r} * a{c}", f"    B{r}{c} = u{r} * b{c} + w{r} * c{c}",
                 f"    C{r}{c} = {side!r} * (w{r} * b{c} - u{r} * c{c})"]
    for terms, const in funcs:
        parts = [" + ".join(f"{w!r} * {m}{r}{c}" for r, c, w in terms) for m in "ABC"]
        out.append(f"({parts[0]} + {const!r}, {parts[1]}, {parts[2]})")
    return ("def coeffs(n0, n1, n2, a0, a1, a2, b0, b1, b2, c0, c1, c2, u0, u1, u2, w0, w1, w2):\n"
            + "\n".join(body + [f"    return [{', '.join(out)}]"]) + "\n")


def _end_source(funcs, side):
    """Source of ``coeffs(n, a0, b0, c0, u, w, ct, st, G)`` (29 floats, G row by row) -> [(f0, fc, fs)]: the end's
    limit functions of R2(psi) = (R1(psi) R_x(theta))^T G = EA + cos EB + sin EC, where with ra = R_x^T a0 (and rb,
    rc alike) and gn = G^T n (gu, gw alike): EA = ra gn^T, EB = rb gu^T + rc gw^T, EC = side (rb gw^T - rc gu^T)."""
    used = sorted({(r, c) for terms, _ in funcs for r, c, _ in terms})
    rows, cols = sorted({r for r, _ in used}), sorted({c for _, c in used})
    body, out = [], []
    rot = {0: "{x}0", 1: "ct * {x}1 + st * {x}2", 2: "ct * {x}2 - st * {x}1"}   # R_x(theta)^T x, entry r
    for r in rows:
        for x, name in (("a", "ra"), ("b", "rb"), ("c", "rc")):
            body.append(f"    {name}{r} = " + rot[r].format(x=x))
    for c in cols:
        for x, name in (("n", "gn"), ("u", "gu"), ("w", "gw")):
            body.append(f"    {name}{c} = g0{c} * {x}0 + g1{c} * {x}1 + g2{c} * {x}2")
    for r, c in used:
        body += [f"    A{r}{c} = ra{r} * gn{c}", f"    B{r}{c} = rb{r} * gu{c} + rc{r} * gw{c}",
                 f"    C{r}{c} = {side!r} * (rb{r} * gw{c} - rc{r} * gu{c})"]
    for terms, const in funcs:
        parts = [" + ".join(f"{w!r} * {m}{r}{c}" for r, c, w in terms) for m in "ABC"]
        out.append(f"({parts[0]} + {const!r}, {parts[1]}, {parts[2]})")
    return ("def coeffs(n0, n1, n2, a0, a1, a2, b0, b1, b2, c0, c1, c2, u0, u1, u2, w0, w1, w2, ct, st, "
            "g00, g01, g02, g10, g11, g12, g20, g21, g22):\n"
            + "\n".join(body + [f"    return [{', '.join(out)}]"]) + "\n")


def is_rotation(m, tol: float = 1e-6) -> bool:
    """A finite, orthonormal, right-handed 3x3 (nested lists): the check the batch path makes, in scalar math."""
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = m
    # columns' dot products against the identity; ``not x <= tol`` is also True for NaN
    for d in (a0 * a0 + b0 * b0 + c0 * c0 - 1.0, a0 * a1 + b0 * b1 + c0 * c1, a0 * a2 + b0 * b2 + c0 * c2,
              a1 * a1 + b1 * b1 + c1 * c1 - 1.0, a1 * a2 + b1 * b2 + c1 * c2, a2 * a2 + b2 * b2 + c2 * c2 - 1.0):
        if not abs(d) <= tol:
            return False
    return a0 * (b1 * c2 - b2 * c1) - a1 * (b0 * c2 - b2 * c0) + a2 * (b0 * c1 - b1 * c0) > 0


def _angles(m, limits):
    """Euler angles within limits (either family) of a 3x3 tuple matrix, or None when neither family is."""
    i, j, k, s, lo, span, free, unlimited = limits
    sb = s * m[i][k]
    b = math.asin(1.0 if sb > 1.0 else -1.0 if sb < -1.0 else sb)
    a = math.atan2(-s * m[j][k], m[k][k])
    c = math.atan2(-s * m[i][j], m[i][i])
    if unlimited:
        return (a, b, c)
    out = _within(a, b, c, lo, span, free)
    if out is None:
        pi = math.pi
        out = _within(a + pi if a < 0 else a - pi, (pi - b) if b >= 0 else (-pi - b), c + pi if c < 0 else c - pi,
                      lo, span, free)
    return out


def _within(a, b, c, lo, span, free):
    """One family's angles reported the way the batch path does (within [lower, lower + 2pi)), or None."""
    if not free[0]:
        r = (a - lo[0]) % TWO_PI
        if r > span[0]:
            return None
        a = lo[0] + r
    if not free[1]:
        r = (b - lo[1]) % TWO_PI
        if r > span[1]:
            return None
        b = lo[1] + r
    if not free[2]:
        r = (c - lo[2]) % TWO_PI
        if r > span[2]:
            return None
        c = lo[2] + r
    return (a, b, c)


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
    sqrt = math.sqrt
    gx, gy, gz = float(g[0]), float(g[1]), float(g[2])
    dist = sqrt(gx * gx + gy * gy + gz * gz)
    if dist > _EPS:
        n0, n1, n2 = gx / dist, gy / dist, gz / dist
    else:
        n0, n1, n2 = sl.rest_dir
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
            hlo, hspan = sl.hlo, sl.hspan
            r1 = (sl.phi + w - hlo) % TWO_PI
            r2 = (sl.phi - w - hlo) % TWO_PI
            o1 = 0.0 if r1 <= hspan else min(r1 - hspan, TWO_PI - r1)
            o2 = 0.0 if r2 <= hspan else min(r2 - hspan, TWO_PI - r2)
            r = r2 if o2 < o1 else r1
            if r > hspan:
                r = hspan if r - hspan < TWO_PI - r else 0.0
            theta = hlo + r
    ct, st = math.cos(theta), math.sin(theta)
    (d10, d11, d12), (d20, d21, d22) = sl.d1, sl.d2
    p0, p1, p2 = d10 + d20, d11 + ct * d21 - st * d22, d12 + st * d21 + ct * d22
    pn = sqrt(p0 * p0 + p1 * p1 + p2 * p2)
    a0, a1, a2 = p0 / pn, p1 / pn, p2 / pn
    k = a0 * d10 + a1 * d11 + a2 * d12
    b0, b1, b2 = d10 - k * a0, d11 - k * a1, d12 - k * a2
    bn = sqrt(b0 * b0 + b1 * b1 + b2 * b2)
    if bn > _EPS:
        b0, b1, b2 = b0 / bn, b1 / bn, b2 / bn
    else:  # straight limb: the side the hinge bends to, e_x x a0
        b1, b2 = -a2 * sl.bend, a1 * sl.bend
        bn = sqrt(b1 * b1 + b2 * b2)
        b0, b1, b2 = 0.0, b1 / bn, b2 / bn
    c0, c1, c2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
    for x0, x1, x2 in (sl.p, sl.f):
        k = n0 * x0 + n1 * x1 + n2 * x2
        u0, u1, u2 = x0 - k * n0, x1 - k * n1, x2 - k * n2
        un = sqrt(u0 * u0 + u1 * u1 + u2 * u2)
        if un > _EPS:
            u0, u1, u2 = u0 / un, u1 / un, u2 / un
            break
    w0, w1, w2 = n1 * u2 - n2 * u1, n2 * u0 - n0 * u2, n0 * u1 - n1 * u0
    frames = (n0, n1, n2, a0, a1, a2, b0, b1, b2, c0, c1, c2, u0, u1, u2, w0, w1, w2)
    funcs = sl.root_coeffs(*frames)
    if goal is None:
        table = sl.joints[0]["table"]
    else:
        (g00, g01, g02), (g10, g11, g12), (g20, g21, g22) = goal
        funcs += sl.end_coeffs(*frames, ct, st, g00, g01, g02, g10, g11, g12, g20, g21, g22)
        table = sl.both_table
    psi = _pick(funcs, table, swivel)
    if psi is None:
        return None
    # R1(psi) = n a0^T + U b0^T + W c0^T, (U, W) = (u, w) turned by psi about side * n
    cp, sp = math.cos(psi), math.sin(psi)
    ss = sl.side * sp
    U0, U1, U2 = cp * u0 + ss * w0, cp * u1 + ss * w1, cp * u2 + ss * w2
    W0, W1, W2 = cp * w0 - ss * u0, cp * w1 - ss * u1, cp * w2 - ss * u2
    R1 = ((n0 * a0 + U0 * b0 + W0 * c0, n0 * a1 + U0 * b1 + W0 * c1, n0 * a2 + U0 * b2 + W0 * c2),
          (n1 * a0 + U1 * b0 + W1 * c0, n1 * a1 + U1 * b1 + W1 * c1, n1 * a2 + U1 * b2 + W1 * c2),
          (n2 * a0 + U2 * b0 + W2 * c0, n2 * a1 + U2 * b1 + W2 * c1, n2 * a2 + U2 * b2 + W2 * c2))
    ang1 = _angles(R1, sl.limits[0])
    if ang1 is None:
        return None
    ori = 0.0
    if goal is None:
        ang2, q2 = sl.end_zero_angles, sl.end_zero_quat
        if ang2 is None:
            return None
    else:
        # R2 = (R1 Rh)^T G = ra gn^T + rb gU^T + rc gW^T (r* = Rh^T of the rest frame, g* = G^T of the target's)
        ra0, ra1, ra2 = a0, ct * a1 + st * a2, ct * a2 - st * a1
        rb0, rb1, rb2 = b0, ct * b1 + st * b2, ct * b2 - st * b1
        rc0, rc1, rc2 = c0, ct * c1 + st * c2, ct * c2 - st * c1
        gn0, gn1, gn2 = g00 * n0 + g10 * n1 + g20 * n2, g01 * n0 + g11 * n1 + g21 * n2, g02 * n0 + g12 * n1 + g22 * n2
        gU0, gU1, gU2 = g00 * U0 + g10 * U1 + g20 * U2, g01 * U0 + g11 * U1 + g21 * U2, g02 * U0 + g12 * U1 + g22 * U2
        gW0, gW1, gW2 = g00 * W0 + g10 * W1 + g20 * W2, g01 * W0 + g11 * W1 + g21 * W2, g02 * W0 + g12 * W1 + g22 * W2
        R2 = ((ra0 * gn0 + rb0 * gU0 + rc0 * gW0, ra0 * gn1 + rb0 * gU1 + rc0 * gW1, ra0 * gn2 + rb0 * gU2 + rc0 * gW2),
              (ra1 * gn0 + rb1 * gU0 + rc1 * gW0, ra1 * gn1 + rb1 * gU1 + rc1 * gW1, ra1 * gn2 + rb1 * gU2 + rc1 * gW2),
              (ra2 * gn0 + rb2 * gU0 + rc2 * gW0, ra2 * gn1 + rb2 * gU1 + rc2 * gW1, ra2 * gn2 + rb2 * gU2 + rc2 * gW2))
        ang2 = _angles(R2, sl.limits[1])
        if ang2 is None:
            return None
        q2 = _quat(R2)
        # the solved end rotation R1 Rh R2 against the goal: the angle of G^T (R1 Rh) R2, from the products as
        # computed (not assumed), so rounding shows up as it does in the batch path
        (x00, x01, x02), (x10, x11, x12), (x20, x21, x22) = R1
        (y00, y01, y02), (y10, y11, y12), (y20, y21, y22) = R2
        P = ((x00, ct * x01 + st * x02, ct * x02 - st * x01), (x10, ct * x11 + st * x12, ct * x12 - st * x11),
             (x20, ct * x21 + st * x22, ct * x22 - st * x21))
        (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = (
            (p0_ * y00 + p1_ * y10 + p2_ * y20, p0_ * y01 + p1_ * y11 + p2_ * y21, p0_ * y02 + p1_ * y12 + p2_ * y22)
            for p0_, p1_, p2_ in P)
        sx = (g02 * m01 + g12 * m11 + g22 * m21) - (g01 * m02 + g11 * m12 + g21 * m22)
        sy = (g00 * m02 + g10 * m12 + g20 * m22) - (g02 * m00 + g12 * m10 + g22 * m20)
        sz = (g01 * m00 + g11 * m10 + g21 * m20) - (g00 * m01 + g10 * m11 + g20 * m21)
        tr = (g00 * m00 + g10 * m10 + g20 * m20) + (g01 * m01 + g11 * m11 + g21 * m21) + \
            (g02 * m02 + g12 * m12 + g22 * m22)
        ori = math.atan2(sqrt(sx * sx + sy * sy + sz * sz), tr - 1.0)
    (x00, x01, x02), (x10, x11, x12), (x20, x21, x22) = R1
    ex = x00 * p0 + x01 * p1 + x02 * p2 - gx
    ey = x10 * p0 + x11 * p1 + x12 * p2 - gy
    ez = x20 * p0 + x21 * p1 + x22 * p2 - gz
    q = (_quat(R1), (math.cos(0.5 * theta), math.sin(0.5 * theta), 0.0, 0.0), q2)
    reached = sl.rmin - 1e-12 <= dist <= sl.rmax + 1e-12
    angles = (ang1, (theta, 0.0, 0.0), ang2)
    return q, (reached, abs(dist - dc), True, psi, angles, sqrt(ex * ex + ey * ey + ez * ez), ori)


def _pick(funcs, table, swivel):
    """The swivel rule of :func:`.swivel.choose_swivel` for one target; None when nothing is feasible."""
    pi = math.pi
    req = None
    if swivel is not None:
        req = (float(swivel) + pi) % TWO_PI - pi
        if table[_key(funcs, req)]:
            return req   # within every limit: the answer whatever the arcs are
    roots = []
    bit = 1
    sqrt, atan2, acos = math.sqrt, math.atan2, math.acos
    for f0, fc, fs in funcs:
        r = sqrt(fc * fc + fs * fs)
        if r > 1e-14 and -r <= f0 <= r:
            d = atan2(fs, fc)
            w = acos(-f0 / r)
            # d in [-pi, pi], w in [0, pi]: d + w can only pass pi, d - w only -pi
            x = d + w
            roots.append((x - TWO_PI if x > pi else x, bit))
            x = d - w
            roots.append((x + TWO_PI if x < -pi else x, bit))
        bit <<= 1
    if not roots:
        return (0.0 if swivel is None else req) if table[_key(funcs, 0.0)] else None
    roots.sort()
    angs, bits = zip(*roots)
    # arc t runs from root t to root t + 1 (the last one round to the first); the signs are read once, in the
    # middle of the longest arc, and flipped root by root from there
    lengths = [y - x for x, y in zip(angs, angs[1:])]
    lengths.append(angs[0] + TWO_PI - angs[-1])
    ref = lengths.index(max(lengths))
    key = _key(funcs, angs[ref] + 0.5 * lengths[ref]) ^ bits[ref]
    # one sweep round the circle from the reference arc; arcs below _ARC (coincident roots, e.g. the two limits of
    # a half-turn range) neither break nor extend a run. A run still open at the end joins the one the sweep
    # started in, when nothing broke it before that.
    runs, cur, first_open, broke = [], None, None, False
    for bit, start, ln in zip(bits[ref:] + bits[:ref], angs[ref:] + angs[:ref], lengths[ref:] + lengths[:ref]):
        key ^= bit
        if ln <= _ARC:
            continue
        if table[key]:
            if cur is None:
                cur = [start, 0.0]
                if first_open is None and not broke:
                    first_open = cur
            cur[1] += ln
        else:
            broke = True
            if cur is not None:
                runs.append(cur)
                cur = None
    if not broke:
        return 0.0 if swivel is None else req
    if cur is not None:
        if first_open is not None:
            first_open[0] = cur[0]
            first_open[1] += cur[1]
        else:
            runs.append(cur)
    runs = [r for r in runs if r[1] > 0]
    if not runs:
        return None
    if swivel is None:
        st, ln = max(runs, key=lambda r: r[1])
        return (st + 0.5 * ln + pi) % TWO_PI - pi
    best = None
    for st, ln in runs:
        for edge in (st, st + ln):
            d = abs((req - edge + pi) % TWO_PI - pi)
            if best is None or d < best[0]:
                best = (d, edge)
    return (best[1] + pi) % TWO_PI - pi
