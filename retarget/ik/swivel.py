"""Feasible swivel angles: joint limits turned into arcs of the swivel circle, in closed form, batch-first.

Each limited spherical joint's rotation is M(psi) = M0 + cos(psi) Mc + sin(psi) Ms. An Euler angle of it reaches a
limit (or the joint reaches gimbal lock, where its outer angles may jump) exactly where one of a few equations
``A cos psi + B sin psi + C = 0`` holds (:meth:`SphericalLimits.root_equations`), each with at most two roots.
Between consecutive roots nothing changes, so one evaluation at each arc's midpoint classifies the whole arc.
Adjacent feasible arcs merge into runs around the circle; the free swivel is the middle of the longest run
(IKAN's rule), a requested swivel outside every run moves to the nearest run end, and where no run exists the
angle of least total violation is taken (and the caller flags it).
"""
from __future__ import annotations

import numpy as np

from .spherical import TWO_PI, wrap

_EPS = 1e-14


def _roots(a, b, c):
    """Roots of a cos psi + b sin psi + c = 0, each (N, E) -> (N, 2E) in [-pi, pi), NaN where there is none."""
    r = np.hypot(a, b)
    ok = r > _EPS
    ratio = -c / np.where(ok, r, 1.0)
    ok &= np.abs(ratio) <= 1.0
    w = np.arccos(np.clip(ratio, -1.0, 1.0))
    d = np.arctan2(b, a)
    out = wrap(np.concatenate([d + w, d - w], axis=1))
    return np.where(np.concatenate([ok, ok], axis=1), out, np.nan)


def violation(joints, psi):
    """Total limit violation (radians) of every joint at swivel angles psi (N, K) -> (N, K)."""
    cos, sin = np.cos(psi), np.sin(psi)
    total = np.zeros(psi.shape)
    for lim, m0, mc, ms in joints:
        e = np.stack([m0[:, r, c][:, None] + cos * mc[:, r, c][:, None] + sin * ms[:, r, c][:, None]
                      for r, c in lim.entry_index()])
        one, two = lim.angles(e)
        total += np.minimum(lim.violation(one).sum(0), lim.violation(two).sum(0))
    return total


def choose_swivel(joints, n: int, preferred=None):
    """Pick swivel angles for N limbs.

    joints     list of (SphericalLimits, M0, Mc, Ms) with M* (N, 3, 3): the limited joints that move with psi
    preferred  (N,) requested swivel angles (rad), or None for the free swivel (middle of the longest feasible run)
    Returns psi (N,) and feasible (N,) bool (False: no angle satisfies every limit; psi is the least-violating one).
    """
    pref = None if preferred is None else wrap(np.broadcast_to(np.asarray(preferred, float), (n,)))
    eqs = [lim.root_equations(m0, mc, ms) for lim, m0, mc, ms in joints if not lim.unlimited]
    if not eqs or n == 0:
        return (np.zeros(n) if pref is None else pref.copy()), np.ones(n, bool)
    a, b, c = (np.concatenate([e[t] for e in eqs], axis=1) for t in range(3))
    roots = np.sort(_roots(a, b, c), axis=1)                     # NaN sort last
    k = roots.shape[1]
    count = np.sum(~np.isnan(roots), axis=1)
    first = np.where(count > 0, roots[:, 0], -np.pi)
    starts = np.where(np.isnan(roots), (first + TWO_PI)[:, None], roots)
    starts[:, 0] = first
    ends = np.concatenate([starts[:, 1:], (first + TWO_PI)[:, None]], axis=1)
    lengths = ends - starts
    feas = (violation(joints, 0.5 * (starts + ends)) <= 0.0) & (lengths > 0)
    breaker = ~feas & (lengths > 0)
    whole = ~breaker.any(axis=1)                                  # every angle is feasible

    # roll each row to begin just after its first infeasible arc, so runs never wrap around the row's end
    b0 = np.argmax(breaker, axis=1)
    idx = np.arange(k)[None, :] + b0[:, None] + 1
    lap = idx >= k
    idx %= k
    rs = np.take_along_axis(starts, idx, 1) + TWO_PI * lap
    rl = np.take_along_axis(lengths, idx, 1)
    rf = np.take_along_axis(feas, idx, 1)
    rb = np.take_along_axis(breaker, idx, 1)
    run = np.cumsum(rb, axis=1) - rb                              # breakers before each arc = its run number
    rows = np.arange(n)[:, None]
    run_len = np.bincount((rows * (k + 1) + run).ravel(), weights=(rl * rf).ravel(),
                          minlength=n * (k + 1)).reshape(n, k + 1)
    run_start = np.zeros((n, k + 1))
    run_start[:, 0] = rs[:, 0]
    br, bt = np.nonzero(rb)
    run_start[br, run[br, bt] + 1] = rs[br, bt] + rl[br, bt]
    best = np.argmax(run_len, axis=1)
    best_len = run_len[np.arange(n), best]
    feasible = whole | (best_len > 0)

    if pref is None:
        psi = wrap(run_start[np.arange(n), best] + 0.5 * best_len)
        psi = np.where(whole, 0.0, psi)
    else:
        psi = pref.copy()
        bad = ~whole & feasible & (violation(joints, pref[:, None])[:, 0] > 0.0)
        if bad.any():
            p = pref[bad][:, None]
            s, ln = run_start[bad], run_len[bad]
            e = s + ln
            ds, de = np.abs(wrap(p - s)), np.abs(wrap(p - e))
            ds = np.where(ln > 0, ds, np.inf)
            de = np.where(ln > 0, de, np.inf)
            use_end = de < ds
            dist = np.where(use_end, de, ds)
            j = np.argmin(dist, axis=1)
            r = np.arange(len(j))
            psi[bad] = wrap(np.where(use_end[r, j], e[r, j], s[r, j]))

    stuck = ~feasible
    if stuck.any():
        # no feasible arc: take the least-violating angle among the arc ends, their midpoints and a coarse ring
        sub = [(lim, m0[stuck], mc[stuck], ms[stuck]) for lim, m0, mc, ms in joints]
        ring = np.broadcast_to(np.linspace(-np.pi, np.pi, 48, endpoint=False), (int(stuck.sum()), 48))
        cand = np.concatenate([starts[stuck], 0.5 * (starts + ends)[stuck], ring], axis=1)
        v = violation(sub, cand)
        psi[stuck] = wrap(cand[np.arange(len(cand)), np.argmin(v, axis=1)])
    return psi, feasible
