import numpy as np
import pytest

from rig import Clip, RigError, humanoid
from rig.rotation import quat_from_axis_angle, quat_to_axis_angle


def test_keyframes_interpolate_by_slerp_at_the_clip_rate():
    s = humanoid(1)
    j = s.index("l_elbow")
    rot = np.tile(np.array([1.0, 0, 0, 0]), (2, len(s), 1))
    rot[1, j] = quat_from_axis_angle([1, 0, 0], -1.2)
    clip = Clip.from_keyframes(s, [0.0, 1.0], rot, [s.centers[0], s.centers[0] + [0, 0, 1.0]], rate=10)
    assert clip.frames == 11
    _, ang = quat_to_axis_angle(clip.rotations[:, j])
    assert np.allclose(ang, np.linspace(0, 1.2, 11))
    assert np.allclose(clip.root_position[:, 2], s.centers[0, 2] + np.linspace(0, 1, 11))


def test_sample_holds_the_ends_and_resample_keeps_the_duration():
    s = humanoid(1)
    clip = Clip.rest(s, 31, rate=30)
    clip.root_position[:, 0] = np.linspace(0, 1, 31)
    out = clip.sample([-1.0, 0.5, 5.0])
    assert np.allclose(out.root_position[:, 0], [0.0, 0.5, 1.0])
    r = clip.resample(100)
    assert r.frames == 101 and r.duration == pytest.approx(1.0)


def test_euler_conversions_round_trip():
    s = humanoid(1)
    rng = np.random.default_rng(0)
    a = rng.uniform(-1, 1, (5, len(s), 3))
    clip = Clip.from_euler(s, a, "ZYX")
    assert np.allclose(Clip.from_euler(s, clip.euler("ZYX"), "ZYX").positions(), clip.positions())


def test_bad_clips_are_refused():
    s = humanoid(1)
    with pytest.raises(RigError, match="rotations must be"):
        Clip(s, np.zeros((3, 5, 4)), np.zeros((3, 3)), 30)
    with pytest.raises(RigError, match="rate must be positive"):
        Clip.rest(s, 2, rate=0)
    with pytest.raises(RigError, match="strictly increasing"):
        Clip.from_keyframes(s, [0, 0], np.zeros((2, len(s), 4)), np.zeros((2, 3)))
    with pytest.raises(RigError, match="outside the clip"):
        Clip.rest(s, 2).pose(5)
