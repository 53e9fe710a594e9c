"""Feasible swivel angles: joint limits turned into arcs of the swivel circle, in closed form, batch-first.

Each limited spherical joint's rotation is M(psi) = M0 + cos(psi) Mc + sin(psi) Ms, and each of its per-axis limits
is the sign of a function ``f = A cos psi + B sin psi + C`` of its entries (:meth:`SphericalLimits.functions`; both
Euler families are read from the same signs through :attr:`SphericalLimits.sign_table`). Each function has at most
two roots, and between consecutive roots no sign changes: the signs are evaluated once, on the longest arc, and
flipped root by root around the circle, which classifies every arc without evaluating it. Adjacent feasible arcs
merge into runs; the free swivel is the middle of the longest run (IKAN's rule), a requested swivel outside every
run moves to the nearest run end, and where no run exists the angle of least total violation is taken (and the
caller flags it). A requested swivel that is already within every limit is its own answer: those rows are accepted
from one evaluation of the signs and never build the arcs.
"""
from __future__ import annotations

import numpy as np

from rig.rotation import TWO_PI, wrap_angle

_EPS = 1e-14
_ARC = 1e-12


def violation(joints, psi, chunk: int = 4096):
    """Total limit violation (radians) of every joint at swivel angles psi (N, K) -> (N, K).

    Worked in row chunks: the temporaries of a whole batch would not stay in cache."""
    total = np.zeros(psi.shape)
    for lo in range(0, psi.shape[0], chunk):
        sl = slice(lo, lo + chunk)
        cos, sin = np.cos(psi[sl]), np.sin(psi[sl])
        for lim, m0, mc, ms in joints:
            e = np.stack([m0[sl, r, c][:, None] + cos * mc[sl, r, c][:, None] + sin * ms[sl, r, c][:, None]
                          for r, c in lim.entry_index()])
            one, two = lim.angles(e)
            total[sl] += np.minimum(lim.violation(one).sum(0), lim.violation(two).sum(0))
    return total


def _key_at(fa, fb, fc, psi):
    """Sign pattern (N,) of the limit functions (N, E) at one angle per row, psi (N,)."""
    c, s = np.cos(psi)[:, None], np.sin(psi)[:, None]
    v = fa * c
    v += fb * s
    v += fc
    return (v > 0) @ (1 << np.arange(fa.shape[1]))


#: roots are sorted as floats carrying their function's index in their lowest mantissa bits (one np.sort instead of
#: argsort + take_along_axis, which costs 4-10x more on rows this short); shifted into [8, 16) they share one
#: exponent, so the four index bits of up to 16 functions move a root by at most 16 ulps of 16: ~3e-14 rad, well
#: below the _ARC (1e-12) under which coincident roots merge
_SHIFT = 12.0
_NONE = 100.0   # stands in for a missing root: sorts after every real one


def _sorted_roots(fa, fb, fc):
    """Roots of the limit functions (N, E), sorted per row: (roots (N, 2E), rad, with values above 2 pi standing in
    for missing roots, sorted last; the index (N, 2E) int64 of the function each root belongs to)."""
    e = fa.shape[1]
    mask = np.int64((1 << max(1, int(e - 1).bit_length())) - 1)
    # sqrt of the sum, not np.hypot (7x slower here; the coefficients are of order one, nothing to overflow)
    r = np.sqrt(fa * fa + fb * fb)
    ratio = -fc / np.maximum(r, _EPS)
    none = (r <= _EPS) | (np.abs(ratio) > 1.0)
    w = np.arccos(np.minimum(np.maximum(ratio, -1.0), 1.0))
    d = np.arctan2(fb, fa)
    d += _SHIFT
    raw = np.empty((fa.shape[0], 2 * e))
    hi, lo = raw[:, :e], raw[:, e:]
    np.add(d, w, out=hi)
    np.subtract(d, w, out=lo)
    # d in [-pi, pi] and w in [0, pi]: d + w can only pass pi, d - w only -pi
    hi -= TWO_PI * (hi > _SHIFT + np.pi)
    lo += TWO_PI * (lo < _SHIFT - np.pi)
    np.copyto(hi, _NONE + _SHIFT, where=none)
    np.copyto(lo, _NONE + _SHIFT, where=none)
    bits = raw.view(np.int64)
    bits &= ~mask
    bits |= np.tile(np.arange(e, dtype=np.int64), 2)
    raw.sort(axis=1)                     # positive floats sort as their bit patterns: the tags travel along
    idx = bits & mask
    bits &= ~mask
    raw -= _SHIFT
    return raw, idx


def choose_swivel(joints, n: int, preferred=None, table=None):
    """Pick swivel angles for N limbs.

    joints     list of (SphericalLimits, M0, Mc, Ms) with M* (N, 3, 3): the limited joints that move with psi
    preferred  (N,) requested swivel angles (rad), or None for the free swivel (middle of the longest feasible run)
    table      the joints' combined sign table (:func:`joint_table`), when the caller keeps it
    Returns psi (N,) and feasible (N,) bool (False: no angle satisfies every limit; psi is the least-violating one).
    """
    pref = None if preferred is None else wrap_angle(np.broadcast_to(np.asarray(preferred, float), (n,)))
    joints = [jt for jt in joints if not jt[0].unlimited]
    if not joints or n == 0:
        return (np.zeros(n) if pref is None else pref.copy()), np.ones(n, bool)
    funcs = [lim.functions(m0, mc, ms) for lim, m0, mc, ms in joints]
    fa, fb, fc = (np.concatenate([f[t] for f in funcs], axis=1) for t in range(3))
    e = fa.shape[1]
    if table is None:
        table = joint_table([jt[0] for jt in joints])
    if e == 0:
        return (np.zeros(n) if pref is None else pref.copy()), np.ones(n, bool)
    if pref is not None:
        # fast accept: a requested swivel within every limit is the answer, whatever the arcs are; only the rest
        # go through the interval machinery
        good = table[_key_at(fa, fb, fc, pref)]
        if good.all():
            return pref.copy(), np.ones(n, bool)
        if good.any():
            rest = ~good
            sub = [(lim, m0[rest], mc[rest], ms[rest]) for lim, m0, mc, ms in joints]
            psi_r, feas_r = choose_swivel(sub, int(rest.sum()), pref[rest], table)
            psi, feasible = pref.copy(), np.ones(n, bool)
            psi[rest], feasible[rest] = psi_r, feas_r
            return psi, feasible
    roots, idx = _sorted_roots(fa, fb, fc)
    # a missing root (sorted last) becomes an empty arc at the end of the turn: it neither breaks nor extends a
    # run, so the sign it "flips" never matters
    flip = np.left_shift(1, idx)                                  # which sign each root flips
    first = roots[:, 0]
    first = np.where(first > TWO_PI, -np.pi, first)
    wrap_end = first + TWO_PI
    starts = np.minimum(roots, wrap_end[:, None])                 # real roots lie in [first, pi]
    starts[:, 0] = first
    ends = np.empty_like(starts)
    ends[:, :-1] = starts[:, 1:]
    ends[:, -1] = wrap_end
    lengths = ends - starts
    # signs on the longest arc (well away from any root), then flipped root by root around the circle
    ref = np.argmax(lengths, axis=1)
    rows = np.arange(n)
    ref_psi = starts[rows, ref] + 0.5 * lengths[rows, ref]
    key_ref = _key_at(fa, fb, fc, ref_psi)
    flip[:, 0] = 0
    prefix = np.bitwise_xor.accumulate(flip, axis=1)
    prefix ^= (key_ref ^ prefix[rows, ref])[:, None]
    # arcs shorter than _ARC are rounding between coincident roots (the two limits of a half-turn range give the
    # same function): they neither break nor extend a run
    real = lengths > _ARC
    feas = table[prefix]
    feas &= real
    breaker = real & ~feas
    whole = ~breaker.any(axis=1)                                  # every angle is feasible
    # runs of feasible arcs: the run ending at arc t has length c_t - c_(last breaker before t), c the cumulative
    # feasible length; the run that crosses +-pi is the tail after the last breaker joined to the head before
    # the first one
    cum = np.cumsum(lengths * feas, axis=1)
    run = cum - np.maximum.accumulate(cum * breaker, axis=1)
    head = ~np.logical_or.accumulate(breaker, axis=1)
    run += head * run[:, -1:]
    run *= feas
    best = np.argmax(run, axis=1)
    best_len = run[rows, best]
    feasible = whole | (best_len > 0)

    if pref is None:
        psi = np.where(whole, 0.0, wrap_angle(ends[rows, best] - 0.5 * best_len))
    else:
        psi = pref.copy()
        bad = ~whole & feasible & ~table[_key_at(fa, fb, fc, pref)]
        if bad.any():
            # every (end - run, end) is a feasible interval and together they cover the feasible set
            p = pref[bad][:, None]
            e, ln = ends[bad], run[bad]
            st = e - ln
            ds = np.where(ln > 0, np.abs(wrap_angle(p - st)), np.inf)
            de = np.where(ln > 0, np.abs(wrap_angle(p - e)), np.inf)
            use_end = de < ds
            j = np.argmin(np.minimum(ds, de), axis=1)
            r = np.arange(len(j))
            psi[bad] = wrap_angle(np.where(use_end[r, j], e[r, j], st[r, j]))

    stuck = ~feasible
    if stuck.any():
        # no feasible arc: take the least-violating angle among the arc ends, their midpoints and a coarse ring
        sub = [(lim, m0[stuck], mc[stuck], ms[stuck]) for lim, m0, mc, ms in joints]
        ring = np.broadcast_to(np.linspace(-np.pi, np.pi, 12, endpoint=False), (int(stuck.sum()), 12))
        cand = np.concatenate([starts[stuck], (starts + 0.5 * lengths)[stuck], ring], axis=1)
        v = violation(sub, cand)
        psi[stuck] = wrap_angle(cand[np.arange(len(cand)), np.argmin(v, axis=1)])
    return psi, feasible


def joint_table(limits):
    """One sign table over all joints' bits (first joint's bits lowest): within limits = every joint within."""
    table = np.ones(1, bool)
    for lim in limits:
        table = (lim.sign_table[:, None] & table[None, :]).ravel()
    return table


def pinned_swivel(joints, which: int, n: int, preferred=None):
    """Swivel angles for limbs where joint ``which`` has one angle pinned at zero (a two-axis joint).

    The pin is one entry of that joint's M(psi) vanishing, ``A cos psi + B sin psi + C = 0``: at most two roots,
    and no search. Of the roots, the one within every limit is taken (the one nearest ``preferred``, 0 by default,
    when both are); with no root within limits, or no root at all, the least-violating candidate (the roots and the
    swivel closest to meeting the pin) is returned and flagged. Returns psi (N,) and feasible (N,) bool.
    """
    lim, m0, mc, ms = joints[which]
    r_, c_ = lim.pinned
    a, b, c = mc[:, r_, c_], ms[:, r_, c_], m0[:, r_, c_]
    r = np.hypot(a, b)
    d = np.arctan2(b, a)
    ratio = -c / np.maximum(r, 1e-300)
    w = np.arccos(np.where(np.abs(ratio) <= 1.0, ratio, np.nan))
    # where the pin cannot be met, the swivel that comes closest (|entry| smallest) stands in for the roots
    near = np.where(np.abs(c + r) < np.abs(c - r), d, d + np.pi)
    cand = wrap_angle(np.stack([d + w, d - w, near], axis=1))
    cand[:, 2] = np.where(np.isnan(w), cand[:, 2], cand[:, 0])
    cand = np.where(np.isnan(cand), cand[:, 2:3], cand)
    v = violation(joints, cand)
    pref = np.zeros(n) if preferred is None else np.broadcast_to(np.asarray(preferred, float), (n,))
    gap = np.abs(wrap_angle(cand - pref[:, None]))
    ok = v <= 1e-10
    pick = np.argmin(np.where(ok, gap, TWO_PI + v), axis=1)
    rows = np.arange(n)
    return cand[rows, pick], ok[rows, pick]
