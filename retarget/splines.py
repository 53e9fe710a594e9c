"""Interpolating cubic splines for motion control (seed 7.3.4, 7.4.1), batch-first numpy.

- :func:`cardinal_matrix` and :func:`cardinal` are the Cardinal spline of seed eqs. 7.13-7.15: a curve through
  control points ``p_k`` with tangents ``s (p_{k+1} - p_{k-1})``, ``s = (1 - tension) / 2``.
- :func:`kochanek_bartels` is the Kochanek-Bartels (TCB) spline through keyframes at arbitrary times, each key with
  its own tension, continuity and bias; with all three zero it is the Catmull-Rom spline (Cardinal, tension 0).
  It lives in :mod:`rig.interpolate` (a clip's keyframes need it and rig imports nothing of ours).
- :class:`ArcLength` tabulates a curve's arc length so it can be traversed by distance rather than by parameter
  (the "double interpolant": a position curve sampled through a distance curve).

Shapes: control points are ``(K, D)`` (or ``(B, K, D)`` for a batch of curves with the same count of points);
parameters and times are ``(N,)`` (or ``(B, N)``). Values are in whatever units the points carry.
"""
from __future__ import annotations

import numpy as np

from rig.errors import RigError
from rig.interpolate import kochanek_bartels as _kochanek_bartels

from .errors import RetargetError

#: Hermite basis rows for [u^3 u^2 u 1] against [P0, P1, T0, T1]
_HERMITE = np.array([[2.0, -2.0, 1.0, 1.0],
                     [-3.0, 3.0, -2.0, -1.0],
                     [0.0, 0.0, 1.0, 0.0],
                     [1.0, 0.0, 0.0, 0.0]])


def cardinal_matrix(tension: float = 0.0) -> np.ndarray:
    """The Cardinal basis matrix M_C of seed eq. 7.15 (4, 4): P(u) = [u^3 u^2 u 1] M_C [p_{k-1} p_k p_{k+1} p_{k+2}]."""
    s = (1.0 - tension) / 2.0
    return np.array([[-s, 2 - s, s - 2, s],
                     [2 * s, s - 3, 3 - 2 * s, -s],
                     [-s, 0.0, s, 0.0],
                     [0.0, 1.0, 0.0, 0.0]])


def _padded(points: np.ndarray, closed: bool) -> np.ndarray:
    """Control points with one phantom point at each end, (..., K + 2, D)."""
    if closed:
        return np.concatenate([points[..., -1:, :], points, points[..., :1, :]], axis=-2)
    # Reflected phantoms give the end sections the tangent of the chord, so the curve neither overshoots nor stalls.
    first = 2 * points[..., :1, :] - points[..., 1:2, :]
    last = 2 * points[..., -1:, :] - points[..., -2:-1, :]
    return np.concatenate([first, points, last], axis=-2)


def cardinal(points, u, tension: float = 0.0, closed: bool = False) -> np.ndarray:
    """Evaluate the Cardinal spline through ``points`` (K, D) or (B, K, D) at curve parameters ``u``.

    ``u`` runs from 0 at the first control point to K - 1 at the last (K for a closed curve), one unit per section;
    shape (N,) for one curve or (B, N) for a batch, or (N,) shared by a batch. Returns (N, D) or (B, N, D). Values
    outside are clamped.
    """
    p = np.asarray(points, float)
    if p.ndim < 2 or p.shape[-2] < 2:
        raise RetargetError(f"a Cardinal spline needs at least 2 control points, got shape {p.shape}")
    k = p.shape[-2]
    sections = k if closed else k - 1
    u = np.clip(np.asarray(u, float), 0.0, sections)
    seg = np.minimum(np.floor(u).astype(np.int64), sections - 1)
    f = u - seg
    pad = _padded(p, closed)
    basis = np.stack([f ** 3, f ** 2, f, np.ones_like(f)], axis=-1) @ cardinal_matrix(tension)  # (..., N, 4)
    idx = seg[..., None] + np.arange(4)  # rows of the padded points, p_{k-1} .. p_{k+2}
    if p.ndim == 2:
        quad = pad[idx]  # (N, 4, D)
    elif u.ndim == 1:  # parameters shared by the batch: one basis, one gather
        return np.einsum("ni,bnid->bnd", basis, pad[:, idx])
    else:
        quad = pad[np.arange(len(pad))[:, None, None], idx]  # (B, N, 4, D)
    return np.einsum("...i,...id->...d", basis, quad)


def cardinal_coefficients(points, tension: float = 0.0) -> np.ndarray:
    """Polynomial coefficients of an open Cardinal spline's sections: (..., K - 1, 4, D), rows for u^3, u^2, u, 1
    of each section's local parameter 0..1 (the same curve as :func:`cardinal`, for evaluating it many times)."""
    p = np.asarray(points, float)
    pad = _padded(p, False)
    k = p.shape[-2]
    quads = np.stack([pad[..., j:j + 4, :] for j in range(k - 1)], axis=-3)  # (..., K - 1, 4, D)
    return np.einsum("ij,...jd->...id", cardinal_matrix(tension), quads)


def kochanek_bartels(times, values, t, tension=0.0, continuity=0.0, bias=0.0, end_tangent: str = "natural",
                     derivative: int = 0) -> np.ndarray:
    """Kochanek-Bartels interpolation of keyframes: :func:`rig.interpolate.kochanek_bartels` (the one copy, which
    the rig's clips use too), with its complaints as this package's error."""
    try:
        return _kochanek_bartels(times, values, t, tension, continuity, bias, end_tangent, derivative)
    except RigError as e:
        raise RetargetError(str(e)) from None


def cardinal_keys(times, values, t, tension: float = 0.0, end_tangent: str = "natural") -> np.ndarray:
    """A Cardinal spline through keyframes at arbitrary times: Kochanek-Bartels with continuity and bias zero."""
    return kochanek_bartels(times, values, t, tension, 0.0, 0.0, end_tangent)


class ArcLength:
    """Arc-length table of a parametric curve, for traversal by distance (seed 7.4.1, Guenter & Parent 1990).

    ``curve`` maps parameters (..., N) to points (..., N, D); it is sampled at ``samples`` parameters per unit of
    ``[u0, u1]``'s length, and chords are summed. A batch of B curves (a function of (B, N) -> (B, N, D)) gives a
    batch of tables.
    """

    def __init__(self, curve, u0: float, u1: float, samples: int = 64, batch: int | None = None):
        n = max(2, int(np.ceil((u1 - u0) * samples)) + 1)
        self.u = np.linspace(u0, u1, n)
        uu = self.u if batch is None else np.broadcast_to(self.u, (batch, n))
        pts = np.asarray(curve(uu), float)
        seg = np.linalg.norm(np.diff(pts, axis=-2), axis=-1)
        self.s = np.concatenate([np.zeros(seg.shape[:-1] + (1,)), np.cumsum(seg, axis=-1)], axis=-1)

    @property
    def length(self) -> np.ndarray:
        """Total length (scalar array, or (B,) for a batch), in the curve's units."""
        return self.s[..., -1]

    def parameter(self, distance) -> np.ndarray:
        """Curve parameters at the given distances from the start: (N,) -> (N,), or (B, N) -> (B, N).
        Distances outside [0, length] are clamped."""
        d = np.asarray(distance, float)
        if self.s.ndim == 1:
            return np.interp(d, self.s, self.u)
        # One interpolation over a batch: offset each curve's table so all tables are one increasing sequence.
        b, n = self.s.shape
        lo = np.arange(b)[:, None] * (self.s[:, -1:].max() + 1.0)
        flat_s = (self.s + lo).ravel()
        flat_u = np.broadcast_to(self.u, (b, n)).ravel()
        dd = np.clip(d, 0.0, self.s[:, -1:]) + lo
        return np.interp(dd.ravel(), flat_s, flat_u).reshape(d.shape)
