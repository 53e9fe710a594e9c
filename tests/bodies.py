"""Bodies the tests of several rooms share: a stepping, arm-swinging clip."""
import numpy as np

from rig import Clip
from rig.rotation import quat_from_euler


def posed_clip(skeleton, frames=8, rate=30.0):
    """A stepping, arm-swinging motion that moves forward along +Z: every limb joint bends."""
    t = np.arange(frames) / rate
    ph = 2 * np.pi * t / max(t[-1], 1e-9) if frames > 1 else np.zeros(1)
    e = np.zeros((frames, len(skeleton), 3))
    ix = skeleton.index
    e[:, ix("l_hip"), 0] = -0.6 * np.sin(ph)
    e[:, ix("r_hip"), 0] = 0.6 * np.sin(ph)
    e[:, ix("l_knee"), 0] = 0.9 * np.maximum(0, np.sin(ph + 1))
    e[:, ix("r_knee"), 0] = 0.9 * np.maximum(0, -np.sin(ph + 1))
    e[:, ix("l_shoulder"), 0] = 0.5 * np.sin(ph)
    e[:, ix("r_shoulder"), 2] = -0.9
    e[:, ix("l_elbow"), 0] = -1.1
    e[:, ix("r_elbow"), 0] = -0.6 - 0.5 * np.cos(ph)
    e[:, ix("vl5"), 1] = 0.3 * np.sin(ph)
    root = np.tile(skeleton.centers[0], (frames, 1))
    root[:, 2] += 0.5 * t
    return Clip(skeleton, quat_from_euler(e, "XYZ"), root, rate)
