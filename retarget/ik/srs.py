"""The SRS chain in closed form (Tolani, Goswami & Badler 2000, implemented from the paper), batch-first.

A limb is a spherical root joint (shoulder, hip), a hinge about the middle joint's local x axis (elbow, knee) and
a spherical end joint (wrist, ankle). In the limb's base frame (the orientation of the root's parent, origin at the
root's centre) with local rotations R1, Rh = R_x(theta), R2 (rig's convention,
world(j) = world(parent) T(offset_j) R_j):

    middle joint  = R1 d1
    end joint     = R1 (d1 + Rh d2)
    end rotation  = R1 Rh R2

d1, d2 are the rest offsets (metres). The hinge angle follows from the root-to-end distance alone; the rest of the
solution is a one-parameter family, the swivel angle psi of the middle joint about the root-to-end axis n. Every
entry of R1(psi) and R2(psi) is affine in (cos psi, sin psi), which is what makes the joint limits analytic
(see :mod:`.swivel`): R1(psi) = A + cos(psi) B + sin(psi) C.

The swivel angle is measured from the projection axis p: psi = 0 puts the middle joint on the side of p (p projected
onto the plane normal to n), and psi turns it about ``side * n`` so that mirrored limbs take mirrored angles.
"""
from __future__ import annotations

import numpy as np

from rig.rotation import TWO_PI, wrap_angle

from ..errors import RetargetError
_EPS = 1e-12


def _unit(v, fallback):
    """Rows of v normalised; rows shorter than ~1e-12 of the limb scale take ``fallback`` (same shape)."""
    # summed left to right, as the compiled kernel does (einsum's order is its own)
    n = np.sqrt(v[..., 0] * v[..., 0] + v[..., 1] * v[..., 1] + v[..., 2] * v[..., 2])
    ok = n > _EPS
    return np.where(ok[..., None], v / np.where(ok, n, 1.0)[..., None], fallback), n


class SRSChain:
    """Geometry of one SRS limb and its closed form.

    d1, d2            (3,) rest offsets of the middle joint from the root and of the end from the middle, metres
    hinge_lower/upper middle-joint limits about its local x axis, radians
    projection        (3,) the projection axis in the base frame (psi = 0 side of the middle joint)
    side              +1 for a left limb, -1 for a right one (the sense in which psi turns)
    """

    def __init__(self, d1, d2, hinge_lower: float, hinge_upper: float, projection, side: float = 1.0):
        self.d1 = np.asarray(d1, float).reshape(3)
        self.d2 = np.asarray(d2, float).reshape(3)
        self.l1, self.l2 = float(np.linalg.norm(self.d1)), float(np.linalg.norm(self.d2))
        if self.l1 < 1e-9 or self.l2 < 1e-9:
            raise RetargetError("an SRS limb needs two segments of non-zero length")
        self.hinge_lower, self.hinge_upper = float(hinge_lower), float(hinge_upper)
        if self.hinge_lower > self.hinge_upper:
            raise RetargetError("hinge lower limit above its upper limit")
        self.hinge_span = self.hinge_upper - self.hinge_lower
        self.side = 1.0 if side >= 0 else -1.0
        p = np.asarray(projection, float).reshape(3)
        self.projection = p / np.linalg.norm(p)
        # a second axis for targets that lie on the projection axis itself (no plane to project into)
        alt = np.array([0.0, 1.0, 0.0]) if abs(self.projection[1]) < 0.9 else np.array([0.0, 0.0, 1.0])
        self.fallback = alt - (alt @ self.projection) * self.projection
        self.fallback /= np.linalg.norm(self.fallback)
        d1, d2 = self.d1, self.d2
        # |d1 + R_x(t) d2|^2 = k0 + 2 (P cos t + Q sin t) = k0 + 2 rho cos(t - phi)
        self.k0 = float(d1 @ d1 + d2 @ d2 + 2.0 * d1[0] * d2[0])
        p_, q_ = d1[1] * d2[1] + d1[2] * d2[2], d1[2] * d2[1] - d1[1] * d2[2]
        self.rho, self.phi = float(np.hypot(p_, q_)), float(np.arctan2(q_, p_))
        cands = [self.hinge_lower, self.hinge_upper]
        for t in (self.phi, self.phi + np.pi):
            if self.hinge_contains(t):
                cands.append(t)
        r = [self.distance(t) for t in cands]
        self.reach_min, self.reach_max = float(min(r)), float(max(r))
        # which way the middle joint sits off the root-end line when the limb is almost straight (fallback frame)
        mid = self.hinge_lower + 0.5 * self.hinge_span if self.hinge_span < TWO_PI else 0.5
        p0 = self.end_rest(np.array([mid]))[0]
        a0 = p0 / np.linalg.norm(p0)
        self._bend_sign = 1.0 if np.cross([1.0, 0.0, 0.0], a0) @ (d1 - (d1 @ a0) * a0) >= 0 else -1.0

    # --- the hinge ---------------------------------------------------------------------------------------------
    def hinge_contains(self, t) -> bool:
        return self.hinge_span >= TWO_PI or (t - self.hinge_lower) % TWO_PI <= self.hinge_span + 1e-12

    def distance(self, theta):
        """Root-to-end distance (m) at hinge angle(s) theta (rad)."""
        return np.sqrt(np.maximum(self.k0 + 2.0 * self.rho * np.cos(np.asarray(theta) - self.phi), 0.0))

    def hinge_angle(self, dist, other: bool = False):
        """Hinge angles (N,) within the limits that put the end at distance ``dist`` (N,) (already in reach).

        Two hinge angles give each distance; when the limits admit both (a limb whose reach is not monotonic in
        the hinge), ``other=True`` returns the second one, and the first one where there is no second.
        Returns (theta (N,), has_other (N,) bool)."""
        n = np.shape(dist)
        if self.rho < _EPS:  # the distance does not depend on the hinge (d2 along the hinge axis)
            return np.full(n, np.clip(0.0, self.hinge_lower, self.hinge_upper)), np.zeros(n, bool)
        c = np.clip((np.asarray(dist) ** 2 - self.k0) / (2.0 * self.rho), -1.0, 1.0)
        w = np.arccos(c)
        lo, span = self.hinge_lower, self.hinge_span
        if span >= TWO_PI:
            both = w > 1e-9
            return wrap_angle(self.phi + np.where(other & both, -w, w)), both
        r1 = (self.phi + w - lo) % TWO_PI
        r2 = (self.phi - w - lo) % TWO_PI
        # distance outside the interval, measured to its nearer end around the circle
        o1 = np.maximum(r1 - span, 0.0)
        o1 = np.minimum(o1, np.where(o1 > 0, TWO_PI - r1, 0.0))
        o2 = np.maximum(r2 - span, 0.0)
        o2 = np.minimum(o2, np.where(o2 > 0, TWO_PI - r2, 0.0))
        first2 = o2 < o1
        both = (o1 <= 1e-12) & (o2 <= 1e-12) & (np.abs(r1 - r2) > 1e-9)
        r = np.where(first2 != (other & both), r2, r1)
        # rounding can leave the root a hair outside; clamp to the nearer limit
        r = np.where(r > span, np.where(r - span < TWO_PI - r, span, 0.0), r)
        return lo + r, both

    def end_rest(self, theta):
        """End-joint positions (N, 3) in the root's frame with R1 = I: d1 + R_x(theta) d2."""
        c, s = np.cos(theta), np.sin(theta)
        d1, d2 = self.d1, self.d2
        return np.stack([np.full_like(c, d1[0] + d2[0]), d1[1] + c * d2[1] - s * d2[2],
                         d1[2] + s * d2[1] + c * d2[2]], axis=-1)

    # --- the swivel family -----------------------------------------------------------------------------------
    def clamp_reach(self, g):
        """Targets (N, 3) -> (unit directions n (N, 3), clamped distances (N,), raw distances (N,))."""
        rest = self.d1 + self.d2
        n, dist = _unit(g, rest / np.linalg.norm(rest) if np.linalg.norm(rest) > _EPS else np.array([0, -1.0, 0]))
        return n, np.clip(dist, self.reach_min, self.reach_max), dist

    def swivel_basis(self, n):
        """Unit n (N, 3) -> (u, v) (N, 3) each: the circle's axes, u from the projection axis, v = side n x u.

        A target on the projection axis leaves no plane to project it into; u then comes from a second axis
        perpendicular to the first (never parallel to n as well)."""
        p, f = self.projection, self.fallback
        uf, _ = _unit(f - _dot(n, f)[:, None] * n, np.broadcast_to(f, n.shape))
        u, _ = _unit(p - _dot(n, p)[:, None] * n, uf)
        return u, self.side * _cross(n, u)

    def root_family(self, n, theta):
        """R1(psi) = A + cos(psi) B + sin(psi) C for unit targets n (N, 3) at hinge angles theta (N,).

        R1(psi) = R_n(side psi) R0 with R0 = [n u w] [a0 b0 c0]^T (w = n x u): the rest frame (end direction a0,
        middle-joint side b0) taken onto the target frame. Because n^T R0 = a0^T, n x u = w and n x w = -u, the three
        parts are sums of outer products: A = n a0^T, B = u b0^T + w c0^T, C = side (w b0^T - u c0^T).
        Returns A, B, C (N, 3, 3), the circle axes u, v (N, 3) and the frames (a0, b0, c0, w) for :meth:`end_family`.
        """
        p0 = self.end_rest(theta)
        a0 = p0 / np.sqrt(p0[:, 0] * p0[:, 0] + p0[:, 1] * p0[:, 1] + p0[:, 2] * p0[:, 2])[:, None]
        d1 = self.d1
        off = d1 - _dot(a0, d1)[:, None] * a0
        # straight limb: the middle joint sits on the side the hinge bends to, e_x x a0 = (0, -a0z, a0y)
        bend = np.stack([np.zeros(len(a0)), -a0[:, 2], a0[:, 1]], axis=-1)
        bend *= self._bend_sign / np.maximum(np.hypot(a0[:, 1], a0[:, 2]), _EPS)[:, None]
        b0, _ = _unit(off, bend)
        c0 = _cross(a0, b0)
        u, v = self.swivel_basis(n)
        w = self.side * v
        a = _outer(n, a0)
        b = _outer_sum(u, b0, w, c0)
        c = _outer_sum(w, b0, u, c0, -1.0)
        if self.side < 0:
            np.negative(c, out=c)
        return a, b, c, u, v, (a0, b0, c0, w)

    def end_family(self, n, u, frames, theta, goal):
        """R2(psi) = (R1(psi) R_x(theta))^T G = EA + cos(psi) EB + sin(psi) EC for end orientations G (N, 3, 3).

        With R1's outer-product parts, (p q^T R_x)^T G = (R_x^T q) (G^T p)^T: every part is again a few outer products.
        """
        a0, b0, c0, w = frames
        ct, st = np.cos(theta)[:, None], np.sin(theta)[:, None]

        def back(x):  # R_x(theta)^T x
            return np.stack([x[:, 0], ct[:, 0] * x[:, 1] + st[:, 0] * x[:, 2], ct[:, 0] * x[:, 2] - st[:, 0] * x[:, 1]],
                            axis=-1)

        ra, rb, rc = back(a0), back(b0), back(c0)
        g0, g1, g2 = goal[:, 0], goal[:, 1], goal[:, 2]      # rows of G: G^T x = x0 g0 + x1 g1 + x2 g2

        def gt(x):
            out = g0 * x[:, 0:1]
            out += g1 * x[:, 1:2]
            out += g2 * x[:, 2:3]
            return out

        gn, gu, gw = gt(n), gt(u), gt(w)
        ea = _outer(ra, gn)
        eb = _outer_sum(rb, gu, rc, gw)
        ec = _outer_sum(rb, gw, rc, gu, -1.0)
        if self.side < 0:
            np.negative(ec, out=ec)
        return ea, eb, ec


def _dot(a, v):
    """Rows of a (N, 3) dotted with one vector v (3,), summed left to right (BLAS's order is its own; the compiled
    kernel sums this way, and the near-straight limb's frame amplifies the last bit)."""
    return a[:, 0] * v[0] + a[:, 1] * v[1] + a[:, 2] * v[2]


def _cross(a, b):
    """Row-wise cross products of (N, 3) arrays (np.cross's generality costs more than the arithmetic here)."""
    return np.stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1], a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                     a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]], axis=-1)


def _outer(a, b):
    """Row-wise outer products (N, 3) x (N, 3) -> (N, 3, 3)."""
    return a[:, :, None] * b[:, None, :]


def _outer_sum(a, b, c, d, sign: float = 1.0):
    """a b^T + sign c d^T row by row, (N, 3) each -> (N, 3, 3), with one temporary instead of two."""
    out = a[:, :, None] * b[:, None, :]
    t = c[:, :, None] * d[:, None, :]
    if sign > 0:
        out += t
    else:
        out -= t
    return out


def hinge_matrix(theta):
    """R_x(theta) (N, 3, 3)."""
    c, s = np.cos(theta), np.sin(theta)
    m = np.zeros(np.shape(theta) + (3, 3))
    m[..., 0, 0] = 1.0
    m[..., 1, 1] = c
    m[..., 2, 2] = c
    m[..., 1, 2] = -s
    m[..., 2, 1] = s
    return m


def at(a, b, c, psi):
    """A + cos(psi) B + sin(psi) C for psi (N,) -> (N, 3, 3)."""
    return a + np.cos(psi)[:, None, None] * b + np.sin(psi)[:, None, None] * c
