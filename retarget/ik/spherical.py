"""Per-axis limits of a spherical joint, read through intrinsic Euler angles of both families.

A spherical joint's rotation is ``R = R_i(a) @ R_j(b) @ R_k(c)`` for an order ``(i, j, k)`` of the local axes (the
same intrinsic convention as :mod:`rig.rotation`). Every rotation has two such angle triples: the principal one with
``b`` in [-pi/2, pi/2] and its twin ``(a + pi, pi - b, c + pi)``. Limits are per axis; a rotation is within limits
when EITHER triple is, which is what lets a shoulder's abduction run past 90 degrees.

Limits are stored per position in the order (``lower[0]`` bounds ``a`` ...), in radians, wrap-aware: an angle is
inside ``[lo, hi]`` when ``(x - lo) mod 2pi <= hi - lo``; a range of 2pi or more is free.

The functions here work on the five matrix entries the decomposition needs, so callers can evaluate them at many
swivel angles at once without building whole matrices.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import RetargetError

TWO_PI = 2.0 * np.pi
_AXES = {"X": 0, "Y": 1, "Z": 2}


def parse_order(order: str) -> tuple[int, int, int]:
    o = order.upper()
    if len(o) != 3 or set(o) - set(_AXES) or len(set(o)) != 3:
        raise RetargetError(f"Euler order must be three distinct axes of XYZ, got {order!r}")
    return _AXES[o[0]], _AXES[o[1]], _AXES[o[2]]


def wrap(x):
    """Angles wrapped into [-pi, pi)."""
    return (np.asarray(x) + np.pi) % TWO_PI - np.pi


@dataclass
class SphericalLimits:
    """Per-axis limits of one spherical joint in one Euler order.

    order         e.g. "XZY": the rotation is R_X(a) R_Z(b) R_Y(c)
    lower, upper  (3,) radians, for a, b, c (the axes in ``order``)
    """

    order: str
    lower: np.ndarray
    upper: np.ndarray

    def __post_init__(self):
        self.ijk = parse_order(self.order)
        i, j, k = self.ijk
        self.s = 1.0 if (i, j, k) in ((0, 1, 2), (1, 2, 0), (2, 0, 1)) else -1.0
        self.lower = np.asarray(self.lower, float).reshape(3)
        self.upper = np.asarray(self.upper, float).reshape(3)
        if np.any(self.lower > self.upper):
            raise RetargetError(f"a lower limit is above its upper limit in {self.lower} / {self.upper}")
        self.span = self.upper - self.lower
        self.free = self.span >= TWO_PI - 1e-12

    @classmethod
    def from_axes(cls, order: str, lower_xyz, upper_xyz) -> "SphericalLimits":
        """Limits given per local axis x, y, z (a skeleton's ``lower``/``upper`` rows), reordered to ``order``."""
        ijk = parse_order(order)
        lo, hi = np.asarray(lower_xyz, float), np.asarray(upper_xyz, float)
        return cls(order, lo[list(ijk)], hi[list(ijk)])

    @property
    def unlimited(self) -> bool:
        return bool(np.all(self.free))

    # --- matrix entries ------------------------------------------------------------------------------------
    def entry_index(self) -> list[tuple[int, int]]:
        """The (row, col) entries the decomposition reads: m_ik, m_jk, m_kk, m_ij, m_ii."""
        i, j, k = self.ijk
        return [(i, k), (j, k), (k, k), (i, j), (i, i)]

    def angles(self, e):
        """Entries (5, ...) as from :meth:`entry_index` -> both families' angles, each (3, ...), in [-pi, pi)."""
        s = self.s
        m_ik, m_jk, m_kk, m_ij, m_ii = e
        b = np.arcsin(np.clip(s * m_ik, -1.0, 1.0))
        a = np.arctan2(-s * m_jk, m_kk)
        c = np.arctan2(-s * m_ij, m_ii)
        # at gimbal lock a and c share one degree of freedom; the atan2 of the tiny pair is still a valid split
        one = np.stack([a, b, c])
        two = wrap(np.stack([a + np.pi, np.pi - b, c + np.pi]))
        return one, two

    def violation(self, ang):
        """Angles (3, ...) -> (3, ...) how far each lies outside its limit (radians, 0 inside)."""
        lo = self.lower.reshape((3,) + (1,) * (np.ndim(ang) - 1))
        span = self.span.reshape(lo.shape)
        over = (ang - lo) % TWO_PI - span
        out = np.where(over > 0, np.minimum(over, TWO_PI - span - over), 0.0)
        return np.where(self.free.reshape(lo.shape), 0.0, out)

    def clip(self, ang):
        """Angles (3, ...) -> the nearest angles within limits, expressed in [lower, lower + 2pi)."""
        lo = self.lower.reshape((3,) + (1,) * (np.ndim(ang) - 1))
        span = self.span.reshape(lo.shape)
        rel = (ang - lo) % TWO_PI
        over = rel - span
        rel = np.where(over > 0, np.where(over < TWO_PI - span - over, span, 0.0), rel)
        return np.where(self.free.reshape(lo.shape), ang, lo + rel)

    def best_angles(self, m):
        """Rotation matrices (..., 3, 3) -> (angles (..., 3) within limits, violation (...,) before clipping).

        Of the two families the one with the smaller total violation is taken and clipped into the limits; for a
        rotation within limits this returns its exact angles (clipping only removes rounding)."""
        e = np.stack([m[..., r, c] for r, c in self.entry_index()])
        one, two = self.angles(e)
        v1 = self.violation(one).sum(0)
        v2 = self.violation(two).sum(0)
        pick = v2 < v1
        ang = np.where(pick, two, one)
        return np.moveaxis(self.clip(ang), 0, -1), np.minimum(v1, v2)

    def matrix(self, ang):
        """Angles (..., 3) in this order -> rotation matrices (..., 3, 3)."""
        out = None
        for pos, axis in enumerate(self.ijk):
            r = _axis_matrix(axis, ang[..., pos])
            out = r if out is None else out @ r
        return out

    def root_equations(self, m0, mc, ms):
        """Equations ``A cos psi + B sin psi + C = 0`` whose roots are where an angle meets a limit or gimbal lock.

        m0, mc, ms (N, 3, 3): the joint rotation M(psi) = m0 + cos(psi) mc + sin(psi) ms.
        Returns A, B, C each (N, E). Both families are covered: a limit L on a first or last angle and L + pi
        are the same line through the origin, and the twin's middle angle has the same sine.
        """
        s = self.s
        i, j, k = self.ijk
        eqs = []

        def ent(r, c):
            return m0[:, r, c], mc[:, r, c], ms[:, r, c]

        if not self.unlimited:
            # middle angle: s m_ik = sin(L), and gimbal lock s m_ik = +-1 where the outer angles may jump
            m_ik = ent(i, k)
            targets = [1.0, -1.0]
            if not self.free[1]:
                targets += [np.sin(self.lower[1]), np.sin(self.upper[1])]
            for t in targets:
                eqs.append((s * m_ik[1], s * m_ik[2], s * m_ik[0] - t))
            for pos, (yr, yc, xr, xc) in ((0, (j, k, k, k)), (2, (i, j, i, i))):
                if self.free[pos]:
                    continue
                y, x = ent(yr, yc), ent(xr, xc)
                for lim in (self.lower[pos], self.upper[pos]):
                    sl, cl = np.sin(lim), np.cos(lim)
                    # atan2(-s y, x) = L  <=>  sin L x + s cos L y = 0 (on the line; the twin takes L + pi)
                    eqs.append(tuple(sl * x[t] + s * cl * y[t] for t in (1, 2, 0)))
        if not eqs:
            z = np.zeros((m0.shape[0], 0))
            return z, z, z
        return tuple(np.stack([q[t] for q in eqs], axis=-1) for t in range(3))


def _axis_matrix(axis: int, angle):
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
