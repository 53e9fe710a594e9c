"""Stance from a foot's own height and speed; pins that the swing blends into."""
import numpy as np

from retarget.feet import BLEND, pin_weights, runs, stance


def test_stance_is_low_and_slow_and_ignores_one_frame_blips():
    f, rate = 60, 30.0
    t = np.arange(f)
    swing = (t >= 20) & (t < 40)
    z = np.where(t < 20, 0.0, np.where(t < 40, (t - 20) / 20 * 0.3, 0.3))
    y = np.where(swing, 0.05 * np.sin(np.pi * (t - 20) / 20), 0.0)
    y[10] = 0.04  # a single-frame glitch in stance
    mask, thr = stance(y, np.stack([np.zeros(f), y, z], axis=1), rate, 0.2)
    # the foot is still (and down) on frames 0-20 and 40-59: lift-off and touch-down frames included
    assert runs(mask).tolist() == [[0, 21], [40, 60]]
    assert thr["height_m"] > 0 and thr["speed_m_s"] > 0


def test_pins_blend_in_and_place_leads_height_by_a_frame():
    mask = np.zeros(30, bool)
    mask[10:20] = True
    w, lead, which = pin_weights(mask)
    assert np.all(w[10:20] == 1) and np.all(lead[9:21] == 1)
    assert w[10 - BLEND - 1] == 0 and 0 < w[9] < 1 and np.all(which[10:20] == 0)
    assert np.all(np.diff(w[:10]) >= 0) and np.all(lead >= w)
