"""Keyframe interpolation with Kochanek-Bartels (TCB) splines (seed 7.3.4), for values and for rotations.

- :func:`kochanek_bartels` interpolates values (angles, positions) through keys at arbitrary times, each key with
  its own tension, continuity and bias; all three zero is Catmull-Rom. :mod:`retarget.splines` re-exports it.
- :func:`quat_kochanek_bartels` does the same for unit quaternions: the tangents are KB's, taken in each key's
  tangent space (the chords are the turns between neighbouring keys), and each section is a cumulative cubic
  Bezier curve on the sphere (Kim, Kim & Shin 1995), so the curve passes through every key, its angular velocity
  is continuous across a key (continuity zero), and two keys give slerp.

Shapes: key times (K,), values (K, D) or (K,), quaternions (K, ..., 4) (w, x, y, z); sample times (N,).
"""
from __future__ import annotations

import numpy as np

from .errors import RigError
from .rotation import quat_conj, quat_exp, quat_log, quat_mul, quat_normalize


def _check_keys(times, count: int) -> np.ndarray:
    times = np.asarray(times, float)
    if times.ndim != 1 or len(times) != count:
        raise RigError(f"keyframes need one time per value, got {times.shape} times and {count} values")
    if len(times) < 2:
        raise RigError("Kochanek-Bartels interpolation needs at least 2 keyframes")
    if np.any(np.diff(times) <= 0):
        raise RigError("keyframe times must be strictly increasing")
    return times


def tcb_tangents(dt, slope, tension=0.0, continuity=0.0, bias=0.0, end_tangent: str = "natural"):
    """Incoming and outgoing tangents (K, ...) of the Kochanek-Bartels spline, in value per second, from the
    key intervals ``dt`` (K-1,) and the chord slopes ``slope`` (K-1, ...) between neighbouring keys."""
    k = len(dt) + 1
    extra = (1,) * (np.ndim(slope) - 1)
    tension, cont, bias = (np.broadcast_to(np.asarray(x, float), (k,)).reshape((k,) + extra)
                           for x in (tension, continuity, bias))
    prev = np.concatenate([slope[:1], slope])  # slope into each key (the ends reuse their one chord)
    nxt = np.concatenate([slope, slope[-1:]])  # slope out of each key
    a = (1 - tension) * (1 + bias)
    b = (1 - tension) * (1 - bias)
    # Kochanek & Bartels 1984, eqs. 8-9, written with chord slopes so unequal key spacing keeps the speed continuous
    # across a key (their eq. 11 adjustment is built in: a slope already divides by its own interval).
    incoming = 0.5 * (a * (1 - cont) * prev + b * (1 + cont) * nxt)
    outgoing = 0.5 * (a * (1 + cont) * prev + b * (1 - cont) * nxt)
    if end_tangent == "zero":
        incoming[0] = outgoing[0] = incoming[-1] = outgoing[-1] = 0.0
    elif end_tangent != "natural":
        raise RigError(f"end_tangent must be 'natural' or 'zero', got {end_tangent!r}")
    return incoming, outgoing


def _sections(times, t):
    """Section index (N,) and local parameter in [0, 1] (N,) of each sample time; outside the keys, the ends."""
    tc = np.clip(t, times[0], times[-1])
    i = np.clip(np.searchsorted(times, tc, side="right") - 1, 0, len(times) - 2)
    return i, (tc - times[i]) / (times[i + 1] - times[i])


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
    v = np.asarray(values, float)
    scalar = v.ndim == 1
    v = v[:, None] if scalar else v
    times = _check_keys(times, len(v))
    t = np.asarray(t, float)
    dt = np.diff(times)
    tin, tout = tcb_tangents(dt, np.diff(v, axis=0) / dt[:, None], tension, continuity, bias, end_tangent)
    i, u = _sections(times, t)
    h = times[i + 1] - times[i]
    f = u[:, None]
    if derivative == 0:
        # per-section cubic coefficients on the K - 1 sections, then one Horner evaluation per sample: a few
        # operations on (N, D) arrays instead of the Hermite basis's dozen
        hk = dt[:, None]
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
        raise RigError(f"derivative must be 0, 1 or 2, got {derivative}")
    return out[:, 0] if scalar else out


def quat_kochanek_bartels(times, quats, t, tension=0.0, continuity=0.0, bias=0.0,
                          end_tangent: str = "natural") -> np.ndarray:
    """Kochanek-Bartels interpolation of rotations: keys ``quats`` (K, ..., 4) at ``times`` (K,) s, sampled at
    ``t`` (N,) -> (N, ..., 4) unit quaternions. Outside the keys the end rotations are held."""
    q = quat_normalize(np.asarray(quats, float))
    times = _check_keys(times, len(q))
    t = np.asarray(t, float)
    dt = np.diff(times)
    # the turn from each key to the next, in the first key's frame; it is the same vector in the second's (a turn
    # leaves its own axis where it is), so KB's tangent formulas apply to these chords as to differences of values
    chord = quat_log(quat_mul(quat_conj(q[:-1]), q[1:]))                          # (K-1, ..., 3) rad
    extra = (1,) * (chord.ndim - 1)
    w_in, w_out = tcb_tangents(dt, chord / dt.reshape((-1,) + extra), tension, continuity, bias, end_tangent)
    h = dt.reshape((-1,) + extra)
    # the section's Bezier control turns: leave key k along its outgoing angular velocity, arrive at key k+1 along
    # its incoming one, and the middle turn joins the two
    om1, om3 = w_out[:-1] * h / 3.0, w_in[1:] * h / 3.0
    om2 = quat_log(quat_mul(quat_mul(quat_exp(-om1), quat_mul(quat_conj(q[:-1]), q[1:])), quat_exp(-om3)))
    i, u = _sections(times, t)
    u = u.reshape((-1,) + extra)
    b1, b2, b3 = 1.0 - (1.0 - u) ** 3, 3.0 * u ** 2 - 2.0 * u ** 3, u ** 3    # cumulative Bernstein basis
    out = quat_mul(quat_mul(quat_mul(q[:-1][i], quat_exp(om1[i] * b1)), quat_exp(om2[i] * b2)), quat_exp(om3[i] * b3))
    return quat_normalize(out)
