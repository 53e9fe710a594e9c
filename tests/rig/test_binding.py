"""Binding (seed 7.5.3.2): parts, two-joint blending near movable joints, the hole fallback, four weights."""
import numpy as np
import pytest

from rig import RigError, humanoid
from rig.binding import bind
from rig.skin import Skin
from rig.skin_default import default_skin


@pytest.mark.parametrize("loa", [1, 2])
def test_default_skin_has_no_unattached_vertex_and_at_most_four_weights(loa, skin):
    s = skin if loa == 1 else default_skin(humanoid(2))
    assert 15_000 <= len(s.vertices) <= 20_000
    assert len(s.unattached) == 0
    assert s.joints.shape[1] == 4
    assert np.allclose(s.weights.sum(axis=1), 1.0)
    assert np.all(s.weights >= 0)


def test_parts_follow_the_seed_thigh_to_hip_upper_arm_to_shoulder(skin, skeleton):
    v = skin.vertices
    mid_thigh = np.flatnonzero((np.abs(v[:, 1] - 0.70) < 0.01) & (v[:, 0] > 0.04) & (v[:, 0] < 0.16))  # not the hand
    mid_upper_arm = np.flatnonzero((np.abs(v[:, 1] - 1.29) < 0.01) & (v[:, 0] > 0.17))
    assert len(mid_thigh) and len(mid_upper_arm)
    assert np.all(skin.joints[mid_thigh, 0] == skeleton.index("l_hip"))
    assert np.all(skin.weights[mid_thigh, 0] > 0.99)
    assert np.all(skin.joints[mid_upper_arm, 0] == skeleton.index("l_shoulder"))


def test_vertices_at_the_knee_are_shared_evenly_by_thigh_and_calf(skin, skeleton):
    knee, hip = skeleton.index("l_knee"), skeleton.index("l_hip")
    v = skin.vertices
    at_knee = np.flatnonzero((np.abs(v[:, 1] - skeleton.centers[knee, 1]) < 0.006) & (v[:, 0] > 0.04))
    assert len(at_knee) > 10
    w = np.zeros((len(at_knee), len(skeleton)))
    np.put_along_axis(w, skin.joints[at_knee], skin.weights[at_knee], axis=1)
    assert np.all(np.abs(w[:, knee] - 0.5) < 0.12) and np.all(np.abs(w[:, hip] - 0.5) < 0.12)
    # farther up the thigh the knee's share falls off, and stops before mid-thigh
    up = np.flatnonzero((np.abs(v[:, 1] - (skeleton.centers[knee, 1] + 0.08)) < 0.006) & (v[:, 0] > 0.04))
    wu = np.zeros((len(up), len(skeleton)))
    np.put_along_axis(wu, skin.joints[up], skin.weights[up], axis=1)
    assert 0.0 < wu[:, knee].mean() < w[:, knee].mean()


def test_a_vertex_far_from_every_bone_is_reported_and_bound_by_the_fallback():
    skel = humanoid(1)
    verts = np.array([[0.2, 1.2, 0.0], [0.1, 0.5, 0.03], [1.2, 0.75, -0.05]])
    skin = Skin(verts, [[0, 1, 2]], np.zeros((3, 4)), np.zeros((3, 4)), skeleton=skel)
    report = bind(skin, reach=0.3)
    assert report.unattached.tolist() == [2]
    assert len(skin.unattached) == 0
    assert skin.joints[2, 0] == skel.index("l_radiocarpal")  # nearest bone: the left hand, 1 m to its side
    assert "1 unattached" in str(report)


def test_binding_needs_a_skeleton():
    with pytest.raises(RigError, match="skeleton"):
        bind(Skin(np.zeros((1, 3)), np.zeros((0, 3)), np.zeros((1, 4)), np.zeros((1, 4))))


def test_imported_weights_stay_and_only_weightless_vertices_get_the_fallback(skin, skeleton):
    from rig.binding import fill_unattached
    v = skin.vertices
    thigh = np.flatnonzero((np.abs(v[:, 1] - 0.70) < 0.01) & (v[:, 0] > 0.04) & (v[:, 0] < 0.16))[:2]
    s = Skin(skin.vertices, skin.faces, skin.joints.copy(), skin.weights.copy(), skeleton=skeleton)
    s.weights[thigh] = 0.0
    fixed = fill_unattached(s)
    assert fixed.tolist() == thigh.tolist() and len(s.unattached) == 0
    keep = np.setdiff1d(np.arange(len(v)), fixed)
    assert np.array_equal(s.weights[keep], skin.weights[keep]) and np.array_equal(s.joints[keep], skin.joints[keep])
    assert np.all(s.joints[thigh, 0] == skeleton.index("l_hip")) and np.all(s.weights[thigh, 0] == 1.0)
