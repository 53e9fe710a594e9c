"""Interpolating cubic splines for motion control (seed 7.3.4, 7.4.1), batch-first numpy.

- :func:`cardinal_matrix` and :func:`cardinal` are the Cardinal spline of seed eqs. 7.13-7.15: a curve through
  control points ``p_k`` with tangents ``s (p_{k+1} - p_{k-1})``, ``s = (1 - tension) / 2``.
- :func:`kochanek_bartels` is the Kochanek-Bartels (TCB) spline through keyframes at arbitrary times, each key with
  its own tension, continuity and bias; with all three zero it is the Catmull-Rom spline (Cardinal, tension 0).
- :class:`ArcLength` tabulates a curve's arc length so it can be traversed by distance rather than by parameter
  (the "double interpolant": a position curve sampled through a distance curve).

Shapes: control points are ``(K, D)`` (or ``(B, K, D)`` for a batch of curves with the same count of points);
parameters and times are ``(N,)`` (or ``(B, N)``). Values are in whatever units the points carry.
"""
from __future__ import annotations

import numpy as np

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


def _tcb_tangents(t, p, tension, continuity, bias, end_tangent):
    """Incoming and outgoing tangents (K, D), in value per second, of the Kochanek-Bartels spline."""
    k = len(t)
    tension = np.broadcast_to(np.asarray(tension, float), (k,))[:, None]
    cont = np.broadcast_to(np.asarray(continuity, float), (k,))[:, None]
    bias = np.broadcast_to(np.asarray(bias, float), (k,))[:, None]
    dt = np.diff(t)
    slope = np.diff(p, axis=0) / dt[:, None]  # (K-1, D) chord slopes
    prev = np.vstack([slope[:1], slope])  # slope into each key (the ends reuse their one chord)
    nxt = np.vstack([slope, slope[-1:]])  # slope out of each key
    a = (1 - tension) * (1 + bias)
    b = (1 - tension) * (1 - bias)
    # Kochanek & Bartels 1984, eqs. 8-9, written with chord slopes so unequal key spacing keeps the speed continuous
    # across a key (their eq. 11 adjustment is built in: a slope already divides by its own interval).
    incoming = 0.5 * (a * (1 - cont) * prev + b * (1 + cont) * nxt)
    outgoing = 0.5 * (a * (1 + cont) * prev + b * (1 - cont) * nxt)
    if end_tangent == "zero":
        incoming[0] = outgoing[0] = incoming[-1] = outgoing[-1] = 0.0
    elif end_tangent != "natural":
        raise RetargetError(f"end_tangent must be 'natural' or 'zero', got {end_tangent!r}")
    return incoming, outgoing


def kochanek_bartels(times, values, t, tension=0.0, continuity=0.0, bias=0.0, end_tangent: str = "natural",
                     derivative: int = 0) -> np.ndarray:
    """Kochanek-Bartels interpolation of keyframes.

    times       (K,) strictly increasing key times, s
    values      (K,) or (K, D) key values (angles in rad, positions in m, ...)
    t           (N,) times to evaluate; outside the keys the end values are held
    tension, continuity, bias: scalars or (K,) per key, each in [-1, 1]; all zero gives Catmull-Rom
    end_tangent "natural" (the end chord's slope) or "zero" (ease in from and out to rest)
    derivative  0 for values, 1 for rates (per second), 2 for accelerations
    Returns (N,) or (N, D) like ``values``.
    """
    times = np.asarray(times, float)
    v = np.asarray(values, float)
    scalar = v.ndim == 1
    v = v[:, None] if scalar else v
    if times.ndim != 1 or len(times) != len(v):
        raise RetargetError(f"keyframes need one time per value, got {times.shape} times and {v.shape} values")
    if len(times) < 2:
        raise RetargetError("Kochanek-Bartels interpolation needs at least 2 keyframes")
    if np.any(np.diff(times) <= 0):
        raise RetargetError("keyframe times must be strictly increasing")
    t = np.asarray(t, float)
    tin, tout = _tcb_tangents(times, v, tension, continuity, bias, end_tangent)
    tc = np.clip(t, times[0], times[-1])
    i = np.clip(np.searchsorted(times, tc, side="right") - 1, 0, len(times) - 2)
    h = times[i + 1] - times[i]
    f = ((tc - times[i]) / h)[:, None]
    if derivative == 0:
        # per-section cubic coefficients on the K - 1 sections, then one Horner evaluation per sample: a few
        # operations on (N, D) arrays instead of the Hermite basis's dozen
        hk = np.diff(times)[:, None]
        a0, a1, m0k, m1k = v[:-1], v[1:], tout[:-1] * hk, tin[1:] * hk
        c2 = 3.0 * (a1 - a0) - 2.0 * m0k - m1k
        c3 = 2.0 * (a0 - a1) + m0k + m1k
        out = a0[i] + f * (m0k[i] + f * (c2[i] + f * c3[i]))
        return out[:, 0] if scalar else out
    p0, p1, m0, m1 = v[i], v[i + 1], tout[i] * h[:, None], tin[i + 1] * h[:, None]
    if derivative == 1:
        out = ((6 * f ** 2 - 6 * f) * p0 + (3 * f ** 2 - 4 * f + 1) * m0 + (-6 * f ** 2 + 6 * f) * p1
               + (3 * f ** 2 - 2 * f) * m1) / h[:, None]
        out = np.where(((t < times[0]) | (t > times[-1]))[:, None], 0.0, out)
    elif derivative == 2:
        out = ((12 * f - 6) * p0 + (6 * f - 4) * m0 + (-12 * f + 6) * p1 + (6 * f - 2) * m1) / (h ** 2)[:, None]
        out = np.where(((t < times[0]) | (t > times[-1]))[:, None], 0.0, out)
    else:
        raise RetargetError(f"derivative must be 0, 1 or 2, got {derivative}")
    return out[:, 0] if scalar else out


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
