"""Keyframe extraction with an error bound, rebuilt through the rig's Kochanek-Bartels splines (seed 7.3.3)."""
import numpy as np
import pytest

from retarget import RetargetError
from retarget.keyframes import extract_keyframes, reconstruct
from rig import Clip, humanoid
from rig.rotation import quat_angle


def wavy_clip(frames=480, rate=120.0, seed=0):
    """Four seconds of every joint swaying about every axis, sampled as densely as motion capture."""
    s = humanoid(1)
    t = np.arange(frames) / rate
    rng = np.random.default_rng(seed)
    amp, hz, ph = rng.uniform(0, 1, (3, len(s), 3)) * np.array([0.8, 1.0, 6.3])[:, None, None]
    root = s.centers[0] + np.outer(t, [0.0, 0.0, 0.4])     # walking forward at 0.4 m/s
    return Clip.from_euler(s, amp * np.sin(2 * np.pi * hz * t[:, None, None] + ph), "ZYX", root, rate=rate)


@pytest.mark.parametrize("bound", [0.05, 0.01, 0.002])
def test_the_rebuilt_clip_stays_within_the_bound_on_every_joint_and_frame(bound):
    clip = wavy_clip()
    keys = extract_keyframes(clip, bound)
    rebuilt = reconstruct(clip, keys.frames)         # rebuilt again, from the keys alone
    err = quat_angle(rebuilt.rotations, clip.rotations)
    assert err.max() <= bound and keys.error == pytest.approx(err.max())
    assert rebuilt.frames == clip.frames and keys.frames[0] == 0 and keys.frames[-1] == clip.frames - 1
    assert np.all(err[keys.frames] < 1e-9)           # the keys themselves come back exactly
    assert len(keys.frames) < clip.frames / 3         # and far fewer of them than frames


def test_a_tighter_bound_needs_more_keys_and_the_root_can_be_bounded_too():
    clip = wavy_clip()
    loose, tight = extract_keyframes(clip, 0.05), extract_keyframes(clip, 0.002)
    assert len(loose.frames) < len(tight.frames)
    clip.root_position[:, 0] = 0.05 * np.sin(2 * np.pi * 3.0 * clip.times)   # a sway the rotations do not show
    rooted = extract_keyframes(clip, 0.05, max_root_error=0.001)
    assert rooted.root_error <= 0.001 and len(rooted.frames) > len(loose.frames)


def test_bounds_must_be_positive():
    with pytest.raises(RetargetError, match="positive angle"):
        extract_keyframes(wavy_clip(10), 0.0)
    with pytest.raises(RetargetError, match="positive distance"):
        extract_keyframes(wavy_clip(10), 0.1, max_root_error=-1.0)
