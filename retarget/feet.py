"""Feet on the ground: stance detection and pinned foot targets, batch-first over frames.

Stance is read from the clip itself: a foot is in stance where its lowest point is near the lowest it gets in the
clip and it moves slowly compared with how fast it swings (thresholds are fractions of the clip's own height
range and speed; a floor on the speed threshold, scaled by leg length, keeps a still clip from reading its
rounding noise as steps). Runs shorter than a few frames are noise and are dropped, gaps as short are filled.
Each stance run pins the foot to one place and heading, flat on the floor; the frames either side blend from the
motion into the pin so the swing stays continuous.
"""
from __future__ import annotations

import numpy as np

#: a stance (or a gap in one) shorter than this many frames is noise
MIN_RUN = 3
#: frames over which a swing foot blends into and out of its pin
BLEND = 4


def runs(mask: np.ndarray) -> np.ndarray:
    """(R, 2) [start, stop) of the True runs of a 1-D boolean array."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return np.stack([np.flatnonzero(d == 1), np.flatnonzero(d == -1)], axis=1)


def _clean(mask: np.ndarray) -> np.ndarray:
    mask = mask.copy()
    for a, b in runs(~mask):  # fill short gaps inside stance (not at the clip's ends)
        if b - a < MIN_RUN and a > 0 and b < len(mask):
            mask[a:b] = True
    for a, b in runs(mask):
        if b - a < MIN_RUN:
            mask[a:b] = False
    return mask


def stance(height: np.ndarray, position: np.ndarray, rate: float, leg_length: float) -> tuple[np.ndarray, dict]:
    """Stance mask (F,) of one foot from its lowest point's height (F,) and its position (F, 3), m; and the
    thresholds used (m, m/s)."""
    f = len(height)
    v = np.zeros(f)
    if f > 1:
        step = np.linalg.norm(np.diff(position[:, [0, 2]], axis=0), axis=1) * rate
        v[1:] = step
        v[0] = step[0]
        v[1:-1] = np.minimum(step[:-1], step[1:])  # a frame is slow if the foot is slow on either side of it
    lo, hi = np.percentile(height, [2, 95])
    h_thr = lo + max(0.5 * (hi - lo), 0.05 * leg_length)
    v_thr = max(0.2 * np.percentile(v, 95), 0.05 * leg_length)
    mask = _clean((height <= h_thr) & (v <= v_thr))
    return mask, {"height_m": round(float(h_thr), 4), "speed_m_s": round(float(v_thr), 4)}


def pin_weights(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Blend weights (F,) towards the pin, for height and for place and heading (1 in stance, falling to 0 over
    BLEND frames outside it), and the index (F,) of the stance run each frame blends towards (-1 where none).

    Place and heading lead the height by a frame: a landing foot is over its pin and flat one frame before it
    touches down, and a foot taking off rises a frame before it moves, so no point touching the floor slides."""
    f = len(mask)
    r = runs(mask)
    w, which = np.zeros(f), np.full(f, -1)
    if not len(r):
        return w, w.copy(), which
    t = np.arange(f)
    # distance (frames) from each frame to each run, 0 inside it
    dist = np.maximum(r[:, 0][None] - t[:, None], 0) + np.maximum(t[:, None] - (r[:, 1][None] - 1), 0)
    near = np.argmin(dist, axis=1)
    d = dist[t, near]
    w = np.clip(1.0 - d / (BLEND + 1), 0.0, 1.0)
    lead = w.copy()
    lead[1:] = np.maximum(lead[1:], w[:-1])
    lead[:-1] = np.maximum(lead[:-1], w[1:])
    which = np.where(lead > 0, near, -1)
    return w, lead, which
