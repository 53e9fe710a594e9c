"""Bodies the tests of several rooms share: a stepping, arm-swinging clip; the shipped humanoid on human feet."""
from pathlib import Path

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


SIM_HUMANOID = Path(__file__).resolve().parents[1] / "profiles" / "sim_humanoid.toml"


def human_feet_humanoid_text() -> str:
    """The shipped humanoid's profile on the skeleton's own human feet (0.073 x 0.04 m soles, 6.2 cm apart): the
    geometry the walk's swing and sag figures were first measured on. The shipped profile stands on longer, wider
    soles further apart ([body] foot_length, [walk] foot_width and step_width), where the stance loads' levers and
    how far a sole can roll differ."""
    text = SIM_HUMANOID.read_text().replace("\nfoot_length = 0.12\n", "\n").replace("foot_width = 0.07",
                                                                                    "foot_width = 0.04")
    text = "\n".join(line for line in text.splitlines() if not line.startswith("step_width =")) + "\n"
    assert "foot_length" not in text and "step_width" not in text and "foot_width = 0.04" in text
    return text

