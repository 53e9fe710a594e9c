"""Keyframe interpolation: Kochanek-Bartels for values and on the sphere for rotations (seed 7.3.4)."""
import numpy as np
import pytest

from rig import Clip, RigError, humanoid
from rig.interpolate import kochanek_bartels, quat_kochanek_bartels
from rig.rotation import quat_angle, quat_conj, quat_from_axis_angle, quat_log, quat_mul, quat_slerp

TIMES = np.array([0.0, 0.3, 0.5, 1.1, 1.4])


def _keys(seed=0, joints=3):
    rng = np.random.default_rng(seed)
    axes = rng.normal(size=(len(TIMES), joints, 3))
    return quat_from_axis_angle(axes, rng.uniform(-1.5, 1.5, (len(TIMES), joints)))


def _angular_velocity(q, t, eps):
    """Body angular velocity (..., 3) rad/s just before and just after ``t`` (one-sided finite differences)."""
    a, m, b = q(np.array([t - eps, t, t + eps]))
    return (quat_log(quat_mul(quat_conj(a), m)) / eps, quat_log(quat_mul(quat_conj(m), b)) / eps)


def test_rotation_spline_passes_through_its_keys():
    keys = _keys()
    out = quat_kochanek_bartels(TIMES, keys, TIMES, tension=0.2, bias=-0.3)
    np.testing.assert_allclose(quat_angle(out, keys), 0.0, atol=1e-12)


def test_rotation_spline_has_no_velocity_jump_at_a_key_where_slerp_has_one():
    keys = _keys(1)
    eps = 1e-6
    kb = lambda t: quat_kochanek_bartels(TIMES, keys, t)  # noqa: E731

    def slerp(t):
        i = np.clip(np.searchsorted(TIMES, t, side="right") - 1, 0, len(TIMES) - 2)
        u = (t - TIMES[i]) / (TIMES[i + 1] - TIMES[i])
        return quat_slerp(keys[i], keys[i + 1], np.broadcast_to(u[:, None], (len(t), keys.shape[1])))

    for tk in TIMES[1:-1]:
        before, after = _angular_velocity(kb, tk, eps)
        speed = np.linalg.norm(after, axis=-1).max()
        # a C1 curve changes its velocity by O(eps) across eps; slerp's changes by the chords' difference
        assert np.linalg.norm(after - before, axis=-1).max() < 1e-3 * speed
        sb, sa = _angular_velocity(slerp, tk, eps)
        assert np.linalg.norm(sa - sb, axis=-1).max() > 0.1 * speed


def test_turns_about_one_axis_follow_the_scalar_spline_of_the_angle():
    """About a fixed axis rotations commute, so the sphere's spline must be the angle's own KB spline."""
    rng = np.random.default_rng(2)
    angle = rng.uniform(-1.2, 1.2, len(TIMES))
    axis = np.array([0.3, -0.5, 0.8])
    t = np.linspace(-0.1, 1.5, 97)
    out = quat_kochanek_bartels(TIMES, quat_from_axis_angle(axis, angle), t, tension=0.3, continuity=0.0, bias=0.2)
    want = quat_from_axis_angle(axis, kochanek_bartels(TIMES, angle, t, 0.3, 0.0, 0.2))
    np.testing.assert_allclose(quat_angle(out, want), 0.0, atol=1e-9)


def test_clip_from_keyframes_is_smooth_at_the_keys_and_hits_them():
    s = humanoid(1)
    rng = np.random.default_rng(3)
    rot = quat_from_axis_angle(rng.normal(size=(len(TIMES), len(s), 3)), rng.uniform(-0.8, 0.8, (len(TIMES), len(s))))
    root = rng.normal(size=(len(TIMES), 3))
    rate = 1000.0
    clip = Clip.from_keyframes(s, TIMES * 1.0, rot, root, rate=rate)
    k = np.round(TIMES * rate).astype(int)
    np.testing.assert_allclose(quat_angle(clip.rotations[k], rot), 0.0, atol=1e-9)
    np.testing.assert_allclose(clip.root_position[k], root, atol=1e-9)
    # the root's velocity from the frames either side of an interior key: equal up to the acceleration's O(1/rate)
    v = np.diff(clip.root_position, axis=0) * rate
    for kk in k[1:-1]:
        assert np.abs(v[kk] - v[kk - 1]).max() < 0.05 * np.abs(v).max()


def test_bad_rotation_keys_are_refused():
    with pytest.raises(RigError, match="strictly increasing"):
        quat_kochanek_bartels([0.0, 1.0, 1.0], _keys()[:3], [0.5])
    with pytest.raises(RigError, match="at least 2"):
        quat_kochanek_bartels([0.0], _keys()[:1], [0.5])
