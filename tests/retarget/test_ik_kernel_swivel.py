"""The compiled swivel rule against a brute-force reading of the same limit functions on a fine grid of angles.

kernel_swivel.choose never evaluates the functions at trial angles (it orders the roots and follows the sign flips),
so a grid that does evaluate them, angle by angle, is an independent check: random functions, random tables of
which sign patterns are within the limits, and the awkward cases built on purpose (coincident roots, a function that
only touches zero, functions with no roots, runs of about half a turn).
"""
import math

import numpy as np
import pytest

from rig.rotation import wrap_angle as wrap
from retarget.ik.kernel_swivel import choose

K = 1 << 16
GRID = -math.pi + 2 * math.pi * np.arange(K) / K
STEP = 2 * math.pi / K


def kernel(fa, fb, fc, table, pref=None):
    e = len(fa)
    keys = np.empty(4 * max(e, 1))
    out = np.zeros(3)
    ok = choose(fa, fb, fc, e, table, 0, pref is not None, 0.0 if pref is None else pref, np.empty(2 * max(e, 1)),
                np.empty(2 * max(e, 1)), keys, keys.view(np.int64), out)
    return bool(ok), out


def runs(fa, fb, fc, table):
    """Feasible runs on the grid: (start index, length in steps), circular; None when every angle is feasible."""
    v = fa[:, None] * np.cos(GRID) + fb[:, None] * np.sin(GRID) + fc[:, None]
    feas = table[((v > 0) * (1 << np.arange(len(fa)))[:, None]).sum(0)]
    if feas.all():
        return None, feas
    start = int(np.argmin(feas))        # begin the walk on an infeasible angle
    f = np.roll(feas, -start)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], f.astype(int), [0]])))
    return [((start + a) % K, b - a) for a, b in zip(edges[::2], edges[1::2])], feas


def random_case(rng, e):
    fa, fb, fc = rng.normal(size=(3, e))
    kind = rng.integers(4)
    if kind == 1 and e >= 2:           # coincident roots: one function twice
        fa[1], fb[1], fc[1] = fa[0], fb[0], fc[0]
    elif kind == 2:                    # a function without roots
        fc[0] = 3.0 * math.hypot(fa[0], fb[0]) * (1 if rng.random() < 0.5 else -1)
    table = rng.random(1 << e) < rng.uniform(0.2, 0.8)
    return fa, fb, fc, table


def resolvable(fa, fb, fc):
    """Whether the grid can see every arc: distinct roots (from acos and atan2, as the numpy path finds them) no
    closer than 8 grid steps."""
    r = np.hypot(fa, fb)
    ratio = -fc / r
    real = np.abs(ratio) <= 1
    w, d = np.arccos(ratio[real]), np.arctan2(fb, fa)[real]
    roots = np.unique(np.round(np.sort(wrap(np.concatenate([d + w, d - w]))), 12))
    if len(roots) < 2:
        return len(roots) == 0
    gaps = np.diff(np.concatenate([roots, roots[:1] + 2 * math.pi]))
    return gaps.min() > 8 * STEP


def gridded_cases(seed, e, count=300):
    """Random cases the grid can read, with their feasible runs: (fa, fb, fc, table, runs, feasible)."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        fa, fb, fc, table = random_case(rng, e)
        if resolvable(fa, fb, fc):
            yield (fa, fb, fc, table, *runs(fa, fb, fc, table))


@pytest.mark.parametrize("e", [1, 2, 3, 6])
def test_free_swivel_is_the_middle_of_the_longest_run(e):
    checked = 0
    for fa, fb, fc, table, rs, feas in gridded_cases(e, e):
        ok, (psi, c, s) = kernel(fa, fb, fc, table)
        assert abs(c - math.cos(psi)) < 1e-12 and abs(s - math.sin(psi)) < 1e-12
        if rs is None:
            assert ok and psi == 0.0
            checked += 1
            continue
        lengths = sorted(n for _, n in rs)
        if not rs or (len(lengths) > 1 and lengths[-1] - lengths[-2] < 8) or lengths[-1] < 8:
            continue                    # ambiguous on the grid (two runs of about the same length, or tiny ones)
        a, n = max(rs, key=lambda r: r[1])
        truth = GRID[a] + 0.5 * (n - 1) * STEP
        assert ok
        assert abs(wrap(psi - truth)) < 2 * STEP, (psi, truth)
        checked += 1
    assert checked > 100


@pytest.mark.parametrize("e", [2, 6])
def test_requested_swivel_is_kept_or_moved_to_the_nearest_feasible_angle(e):
    rng = np.random.default_rng(20 + e)     # the requested angles
    checked = 0
    for fa, fb, fc, table, rs, feas in gridded_cases(10 + e, e):
        if not feas.any():
            continue
        pref = rng.uniform(-math.pi, math.pi)
        ok, (psi, c, s) = kernel(fa, fb, fc, table, pref)
        assert ok
        assert abs(c - math.cos(psi)) < 1e-12 and abs(s - math.sin(psi)) < 1e-12
        i = int(round((pref + math.pi) / STEP)) % K
        if feas[(i - 2) % K] and feas[i] and feas[(i + 2) % K]:
            assert psi == pref          # feasible: honoured exactly
            checked += 1
            continue
        d = np.abs(wrap(GRID[feas] - pref))
        best = GRID[feas][np.argmin(d)]
        # two boundaries about as near as each other (on either side of pref) are ambiguous on the grid
        near = GRID[feas][d < d.min() + 4 * STEP]
        if np.abs(wrap(near - best)).max() > 8 * STEP:
            continue
        assert abs(wrap(psi - best)) < 2 * STEP, (psi, best)
        checked += 1
    assert checked > 100


def test_no_feasible_angle_is_reported():
    rng = np.random.default_rng(7)
    for _ in range(50):
        fa, fb, fc, _ = random_case(rng, 6)
        ok, _ = kernel(fa, fb, fc, np.zeros(64, bool))
        assert not ok
        ok, _ = kernel(fa, fb, fc, np.zeros(64, bool), pref=0.3)
        assert not ok


def test_a_run_of_about_half_a_turn_has_its_exact_middle():
    # one function, feasible where it is positive: the run is the arc where cos(psi - d) > -c, of length 2w
    for w in (math.pi / 2 - 1e-3, math.pi / 2, math.pi / 2 + 1e-3, 0.3, 2.9):
        for d in (-2.0, 0.1, 3.0):
            fa, fb, fc = np.array([math.cos(d)]), np.array([math.sin(d)]), np.array([-math.cos(w)])
            ok, (psi, _, _) = kernel(fa, fb, fc, np.array([False, True]))
            assert ok and abs(wrap(psi - d)) < 1e-12, (w, d, psi)
            # and the complement: the middle is opposite d
            ok, (psi, _, _) = kernel(fa, fb, fc, np.array([True, False]))
            assert ok and abs(wrap(psi - d - math.pi)) < 1e-12, (w, d, psi)


def test_touching_and_coincident_functions_neither_break_nor_split_a_run():
    # f0 = cos(psi) - 1 <= 0 touches zero at psi = 0 only; f1 = -f0 >= 0; f2 twice the same function
    fa = np.array([1.0, -1.0, 0.0, 0.0])
    fb = np.array([0.0, 0.0, 1.0, 1.0])
    fc = np.array([-1.0, 1.0, -0.5, -0.5])
    table = np.zeros(16, bool)
    table[0b0010] = True           # f0 <= 0, f1 > 0, f2 <= 0: feasible where sin(psi) <= 0.5
    table[0b1110] = True           # ...and where sin(psi) > 0.5 too: every angle but the touch point
    ok, (psi, _, _) = kernel(fa, fb, fc, table)
    assert ok and psi == 0.0       # all round feasible (the touch point is no arc)
    table[0b1110] = False          # now only sin(psi) <= 0.5: the run from 5pi/6 round to pi/6, middle -pi/2
    ok, (psi, _, _) = kernel(fa, fb, fc, table)
    assert ok and abs(psi + math.pi / 2) < 1e-12, psi
