"""The compiled swivel rule (:func:`choose`): :func:`.swivel.choose_swivel` for one target, with points for angles.

The numpy path (:mod:`.swivel`) turns every root of every limit function into an angle (an acos and an atan2), sorts
them, and walks the arcs between them. Here the roots stay points on the unit circle: the roots of
``f = a cos psi + b sin psi + c = r cos(psi - d) + c`` are the direction (a, b) / r turned by +-w with
cos w = -c / r, that is ((-ac -+ bS), (-bc +- aS)) / r^2 with S = sqrt(r^2 - c^2): one square root and one division.
Points are ordered by an octant key (a monotone stand-in for the angle, no division), and which limits hold on each
arc follows from the roots passed on the way round: f turns positive at d - w and negative at d + w, and a function
with no two distinct roots keeps the sign of c all round. Nothing is evaluated at trial angles. Runs of feasible
arcs are compared by the same octant key of the turn from their start to their end, and the one answer is the only
angle computed (the middle of the longest run, one atan2, its cosine and sine handed back so the caller needs no
sincos).

The answers are the numpy path's up to rounding (1e-14 rad); ties between runs of equal length to the last few
bits may go either way.
"""
from __future__ import annotations

import math

import numpy as np

from .kernel_math import TWO_PI, jit, jit_inline, wrap

_REPS = 1e-14          # swivel.py's root epsilon
_ARC = 1e-12           # arcs shorter than this are rounding between coincident roots
_TANGENT = 1e-12       # sin w below which a function's two roots are one (it only touches zero); above it
                       # the two keys differ by far more than their tags can move them
_S = math.sqrt(0.5)
TURN = 8.0 * _S        # the octant key of a whole turn
_TAG = np.int64(63)    # low bits of a key's pattern that carry its root's slot


@jit_inline
def octant_key(x, y):
    """A monotone stand-in for the angle of the unit vector (x, y), in [0, 8 sqrt(1/2)) over [0, 2 pi).

    In each octant it is the coordinate that changes fastest there (|slope| >= sqrt(1/2) per radian, so keys
    resolve angles to ~1e-16 everywhere), offset to join the next octant's."""
    # written as selects of cheap values, which compile to branch-free code: the octant of a root is random
    k1 = y if x >= 0.0 else 4.0 * _S - y
    k1 = k1 + TURN if k1 < 0.0 else k1
    k2 = 2.0 * _S - x if y > 0.0 else 6.0 * _S + x
    return k1 if abs(x) >= abs(y) else k2


@jit_inline
def signs_at(fa, fb, fc, e, c, s):
    """Sign pattern of the limit functions at (cos psi, sin psi) = (c, s): bit i set where function i > 0."""
    key = 0
    for i in range(e):
        v = fa[i] * c
        v += fb[i] * s
        v += fc[i]
        if v > 0:
            key |= 1 << i
    return key


@jit_inline
def _passed(state, sl):
    """The sign pattern after passing the root in slot ``sl``: its function's bit set at a d - w (odd slot),
    cleared at a d + w."""
    i = sl >> 1
    return (state & ~(1 << i)) | ((sl & 1) << i)


@jit_inline
def _arc(keyf, o, k, m):
    """Octant-key length of arc k (root k to root k + 1, the last one round the turn to root 0) and its end's
    index; keyf[o:o + m] are the sorted keys."""
    k1 = k + 1 if k < m - 1 else 0
    return keyf[o + k1] - keyf[o + k] + (TURN if k1 == 0 else 0.0), k1


@jit
def choose(fa, fb, fc, e, table, toff, has_pref, pref, rx, ry, keyf, bits, out):
    """The swivel of one target: out[:] = (psi, cos psi, sin psi); returns False where no angle is within every
    limit (the caller then takes the numpy path's least-violation search).

    fa, fb, fc (E,) the limit functions' coefficients; table[toff + pattern] whether a sign pattern is within the
    limits; pref the requested swivel (has_pref) or the free one (the middle of the longest feasible run).
    Work arrays: rx, ry (2E,) the root points by slot (2i + 1: d - w of function i, 2i: its d + w); keyf and
    bits (4E,) one buffer as float64 and int64: the keys of the m roots found, then their slots in angle order
    with their untagged keys in the upper half.
    """
    cp, sp = 1.0, 0.0
    if has_pref:
        cp, sp = math.cos(pref), math.sin(pref)
    out[0], out[1], out[2] = (pref, cp, sp) if has_pref else (0.0, 1.0, 0.0)
    if e == 0:
        return True
    if has_pref and table[toff + signs_at(fa, fb, fc, e, cp, sp)]:
        return True
    # the signs on the arc before the first root (each function as the later of its roots left it: set where its
    # d - w comes after its d + w), and all round for a function without two distinct roots: the sign of c
    state = 0
    o = 2 * e
    for i in range(e):
        # every function's roots are computed and written at fixed slots, with a flag in the upper half of keyf
        # (1 real, -1 missing): nothing here waits on an earlier function's square roots. With r^2 = a^2 + b^2 and
        # S = sqrt(r^2 - c^2) = r sin w the roots are ((-a c -+ b S), (-b c +- a S)) / r^2: one square root and one
        # division (|c| <= r is the numpy path's |ratio| <= 1)
        a, b, c = fa[i], fb[i], fc[i]
        r2 = a * a + b * b
        d2 = r2 - c * c
        ok = (r2 > _REPS * _REPS) & (d2 > _TANGENT * _TANGENT * r2)
        sq = math.sqrt(max(d2, 0.0))
        inv = 1.0 / max(r2, _REPS * _REPS)
        ac, bc, asq, bsq = a * c, b * c, a * sq, b * sq
        x0, y0 = (-ac - bsq) * inv, (asq - bc) * inv      # d + w: f turns negative
        x1, y1 = (bsq - ac) * inv, (-bc - asq) * inv      # d - w: f turns positive
        rx[2 * i], ry[2 * i], rx[2 * i + 1], ry[2 * i + 1] = x0, y0, x1, y1
        keyf[o + 2 * i] = 1.0 if ok else -1.0
        state |= ((not ok) & (c > 0.0)) << i
    # the keys, in a loop of their own over the slots (straight-line selects the compiler vectorises); slot 2i + 1
    # reads its function's flag from slot 2i, by then a key (>= 0) or still -1
    for sl in range(o):
        keyf[o + sl] = octant_key(rx[sl], ry[sl]) if keyf[o + (sl & ~1)] >= 0.0 else -1.0
    for i in range(e):
        state |= ((keyf[o + 2 * i] >= 0.0) & (keyf[o + 2 * i + 1] > keyf[o + 2 * i])) << i
    # the m real ones, packed to the front; keys carry their slot in the lowest 6 bits (non-negative floats order
    # as their bit patterns, and no two are then equal); the tag moves a key by < 64 ulps of 8: ~6e-14
    m = 0
    for sl in range(o):
        keyf[m] = keyf[o + sl]
        bits[m] = (bits[m] & ~_TAG) | sl
        m += keyf[o + sl] >= 0.0
    if m == 0:
        # one arc, the whole turn
        return table[toff + state]
    # rank by counting (no data-dependent branches, where sorting a dozen keys mispredicts half its compares),
    # into the upper half of the buffer: order[k] = slot of the k-th root by angle
    for i in range(m):
        bi = bits[i]
        rank = 0
        for j in range(m):
            rank += bits[j] < bi
        bits[o + rank] = bi
    for k in range(m):
        b = bits[o + k]
        bits[k] = b & _TAG
        bits[o + k] = b & ~_TAG          # the key, untagged, as keyf[o + k]
    # A breaker is an arc of real length outside a limit; runs are walked once round from the first one on.
    first_breaker = -1
    for k in range(m):
        state = _passed(state, bits[k])
        if _arc(keyf, o, k, m)[0] > _ARC and not table[toff + state]:
            first_breaker = k
            break
    if first_breaker < 0:               # every angle is feasible
        return True
    best = -1.0
    b0 = b1 = -1
    near_d = np.inf
    near = 0.0
    run0 = run1 = -1
    k = first_breaker
    for _ in range(m):
        k = k + 1 if k < m - 1 else 0
        sl = bits[k]
        state = _passed(state, sl)
        pl, k1 = _arc(keyf, o, k, m)
        if pl <= _ARC:
            continue
        if table[toff + state]:
            if run0 < 0:
                run0 = sl
            run1 = bits[k1]
            continue
        if run0 < 0:
            continue
        if has_pref:
            # nearest end of a run: interior points of a run are never nearer to an outside angle than its ends
            a0 = math.atan2(ry[run0], rx[run0])
            a1 = math.atan2(ry[run1], rx[run1])
            ds = abs(wrap(pref - a0))
            de = abs(wrap(pref - a1))
            if min(ds, de) < near_d:
                near_d = min(ds, de)
                near = a1 if de < ds else a0
        else:
            # the run's length, as the octant key of the turn from its start to its end
            ln = octant_key(rx[run0] * rx[run1] + ry[run0] * ry[run1], rx[run0] * ry[run1] - ry[run0] * rx[run1])
            if ln > best:
                best, b0, b1 = ln, run0, run1
        run0 = -1
    if has_pref:
        if near_d == np.inf:
            return False
        psi = wrap(near)
        out[0], out[1], out[2] = psi, math.cos(psi), math.sin(psi)
        return True
    if b0 < 0:
        return False
    # the middle of the longest run: the bisector of its ends (turned round when the run passes a half turn);
    # near a half turn the bisector is too short to trust and the angles are taken
    mx, my = rx[b0] + rx[b1], ry[b0] + ry[b1]
    if best > 4.0 * _S:
        mx, my = -mx, -my
    nm = mx * mx + my * my
    if nm >= 1e-2:
        inv = 1.0 / math.sqrt(nm)
        # atan2's (-pi, pi] is already wrap's range
        out[0], out[1], out[2] = math.atan2(my, mx), mx * inv, my * inv
        return True
    turn = math.atan2(rx[b0] * ry[b1] - ry[b0] * rx[b1], rx[b0] * rx[b1] + ry[b0] * ry[b1])
    if turn < 0.0:
        turn += TWO_PI
    psi = wrap(math.atan2(ry[b1], rx[b1]) - 0.5 * turn)
    out[0], out[1], out[2] = psi, math.cos(psi), math.sin(psi)
    return True
