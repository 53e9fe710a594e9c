"""Feasible swivel angles: joint limits turned into arcs of the swivel circle, in closed form, batch-first.

Each limited spherical joint's rotation is M(psi) = M0 + cos(psi) Mc + sin(psi) Ms, and each of its per-axis limits
is the sign of a function ``f = A cos psi + B sin psi + C`` of its entries (:meth:`SphericalLimits.functions`; both
Euler families are read from the same signs through :attr:`SphericalLimits.sign_table`). Each function has at most
two roots, and between consecutive roots no sign changes: the signs are evaluated once, on the longest arc, and
flipped root by root around the circle, which classifies every arc without evaluating it. Adjacent feasible arcs
merge into runs; the free swivel is the middle of the longest run (IKAN's rule), a requested swivel outside every
run moves to the nearest run end, and where no run exists the angle of least total violation is taken (and the
caller flags it).
"""
from __future__ import annotations

import numpy as np

from .spherical import TWO_PI, wrap

_EPS = 1e-14
_ARC = 1e-12


def _roots(a, b, c):
    """Roots of a cos psi + b sin psi + c = 0, each (N, E) -> (N, 2E) in [-pi, pi], NaN where there is none."""
    r = np.hypot(a, b)
    ratio = -c / np.maximum(r, _EPS)
    w = np.arccos(np.where((r > _EPS) & (np.abs(ratio) <= 1.0), ratio, np.nan))  # NaN: no root
    d = np.arctan2(b, a)
    out = np.concatenate([d + w, d - w], axis=1)
    # d in [-pi, pi] and w in [0, pi]: one turn at most brings a root back into range
    out -= TWO_PI * (out > np.pi)
    out += TWO_PI * (out < -np.pi)
    return out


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


def _sign_keys(fa, fb, fc, psi):
    """Sign pattern (N, K) int of the limit functions (N, E) at angles psi (N, K): bit e = (function e > 0)."""
    v = fa[:, None, :] * np.cos(psi)[..., None] + fb[:, None, :] * np.sin(psi)[..., None] + fc[:, None, :]
    return ((v > 0) << np.arange(fa.shape[1])).sum(-1)


def choose_swivel(joints, n: int, preferred=None):
    """Pick swivel angles for N limbs.

    joints     list of (SphericalLimits, M0, Mc, Ms) with M* (N, 3, 3): the limited joints that move with psi
    preferred  (N,) requested swivel angles (rad), or None for the free swivel (middle of the longest feasible run)
    Returns psi (N,) and feasible (N,) bool (False: no angle satisfies every limit; psi is the least-violating one).
    """
    pref = None if preferred is None else wrap(np.broadcast_to(np.asarray(preferred, float), (n,)))
    joints = [jt for jt in joints if not jt[0].unlimited]
    if not joints or n == 0:
        return (np.zeros(n) if pref is None else pref.copy()), np.ones(n, bool)
    funcs = [lim.functions(m0, mc, ms) for lim, m0, mc, ms in joints]
    fa, fb, fc = (np.concatenate([f[t] for f in funcs], axis=1) for t in range(3))
    e = fa.shape[1]
    # one table over all joints' sign bits: within limits = every joint within its limits
    table = np.ones(1, bool)
    for lim, *_ in joints:
        table = (lim.sign_table[:, None] & table[None, :]).ravel()
    if e == 0:
        return (np.zeros(n) if pref is None else pref.copy()), np.ones(n, bool)
    raw = _roots(fa, fb, fc)
    k = raw.shape[1]
    order = np.argsort(raw, axis=1)                                # NaN sort last
    roots = np.take_along_axis(raw, order, 1)
    flip = np.where(np.isnan(roots), 0, (1 << (np.arange(k) % e))[order])   # which sign each root flips
    count = np.sum(~np.isnan(roots), axis=1)
    first = np.where(count > 0, roots[:, 0], -np.pi)
    starts = np.where(np.isnan(roots), (first + TWO_PI)[:, None], roots)
    starts[:, 0] = first
    ends = np.concatenate([starts[:, 1:], (first + TWO_PI)[:, None]], axis=1)
    lengths = ends - starts
    # signs on the longest arc (well away from any root), then flipped root by root around the circle
    ref = np.argmax(lengths, axis=1)
    rows = np.arange(n)
    ref_psi = 0.5 * (starts[rows, ref] + ends[rows, ref])
    key_ref = _sign_keys(fa, fb, fc, ref_psi[:, None])[:, 0]
    prefix = np.bitwise_xor.accumulate(np.concatenate([np.zeros((n, 1), flip.dtype), flip[:, 1:]], axis=1), axis=1)
    keys = prefix ^ (key_ref ^ prefix[rows, ref])[:, None]
    # arcs shorter than _ARC are rounding between coincident roots (the two limits of a half-turn range give the
    # same function): they neither break nor extend a run
    real = lengths > _ARC
    feas = table[keys] & real
    breaker = ~feas & real
    whole = ~breaker.any(axis=1)                                  # every angle is feasible
    # runs of feasible arcs: the run ending at arc t has length c_t - c_(last breaker before t), c the cumulative
    # feasible length; the run that crosses +-pi is the tail after the last breaker joined to the head before
    # the first one
    cum = np.cumsum(np.where(feas, lengths, 0.0), axis=1)
    run = cum - np.maximum.accumulate(np.where(breaker, cum, 0.0), axis=1)
    head = ~np.logical_or.accumulate(breaker, axis=1)
    run += head * run[:, -1:]
    run *= feas
    best = np.argmax(run, axis=1)
    best_len = run[rows, best]
    feasible = whole | (best_len > 0)
    ends2 = ends

    if pref is None:
        psi = np.where(whole, 0.0, wrap(ends2[rows, best] - 0.5 * best_len))
    else:
        psi = pref.copy()
        bad = ~whole & feasible & ~table[_sign_keys(fa, fb, fc, pref[:, None])[:, 0]]
        if bad.any():
            # every (end - run, end) is a feasible interval and together they cover the feasible set
            p = pref[bad][:, None]
            e, ln = ends2[bad], run[bad]
            st = e - ln
            ds = np.where(ln > 0, np.abs(wrap(p - st)), np.inf)
            de = np.where(ln > 0, np.abs(wrap(p - e)), np.inf)
            use_end = de < ds
            j = np.argmin(np.minimum(ds, de), axis=1)
            r = np.arange(len(j))
            psi[bad] = wrap(np.where(use_end[r, j], e[r, j], st[r, j]))

    stuck = ~feasible
    if stuck.any():
        # no feasible arc: take the least-violating angle among the arc ends, their midpoints and a coarse ring
        sub = [(lim, m0[stuck], mc[stuck], ms[stuck]) for lim, m0, mc, ms in joints]
        ring = np.broadcast_to(np.linspace(-np.pi, np.pi, 12, endpoint=False), (int(stuck.sum()), 12))
        cand = np.concatenate([starts[stuck], 0.5 * (starts + ends)[stuck], ring], axis=1)
        v = violation(sub, cand)
        psi[stuck] = wrap(cand[np.arange(len(cand)), np.argmin(v, axis=1)])
    return psi, feasible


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
    cand = wrap(np.stack([d + w, d - w, near], axis=1))
    cand[:, 2] = np.where(np.isnan(w), cand[:, 2], cand[:, 0])
    cand = np.where(np.isnan(cand), cand[:, 2:3], cand)
    v = violation(joints, cand)
    pref = np.zeros(n) if preferred is None else np.broadcast_to(np.asarray(preferred, float), (n,))
    gap = np.abs(wrap(cand - pref[:, None]))
    ok = v <= 1e-10
    pick = np.argmin(np.where(ok, gap, TWO_PI + v), axis=1)
    rows = np.arange(n)
    return cand[rows, pick], ok[rows, pick]
