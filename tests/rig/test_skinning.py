"""The numpy skinning reference: what linear blend and dual-quaternion skinning do to a body."""
import numpy as np
import pytest

from rig import Clip, RigError
from rig.rotation import quat_from_axis_angle
from rig.skinning import dqs, lbs, matrices_to_dual_quats, skin_vertices

from tests.bodies import posed_clip


def test_rest_pose_leaves_the_mesh_in_place(skin, skeleton):
    m = skin.matrices(skeleton, Clip.rest(skeleton).rotations)
    for method in ("lbs", "dqs"):
        assert np.abs(skin_vertices(skin, m, method)[0] - skin.vertices).max() < 1e-9


def test_a_vertex_bound_to_one_joint_moves_rigidly_with_it(skin, skeleton):
    clip = posed_clip(skeleton, frames=3)
    m = skin.matrices(skeleton, clip.rotations, clip.root_position)
    world = clip.world()
    knee = skeleton.index("l_knee")
    only = np.flatnonzero((skin.joints[:, 0] == knee) & (skin.weights[:, 0] > 1 - 1e-12))
    assert len(only) > 100
    rest = skin.vertices[only] - skeleton.centers[knee]
    expect = np.einsum("fab,vb->fva", world[:, knee, :3, :3], rest) + world[:, knee, None, :3, 3]
    for fn in (lbs, dqs):
        got = fn(skin.vertices, skin.joints, skin.weights, m)[:, only]
        assert np.abs(got - expect).max() < 1e-9


def _forearm_twist(skin, skeleton, angle):
    """Skinned wrist-zone radii (around the forearm axis) for a twist of the wrist about that axis."""
    e, w = skeleton.index("l_elbow"), skeleton.index("l_radiocarpal")
    axis = skeleton.centers[w] - skeleton.centers[e]
    axis /= np.linalg.norm(axis)
    rot = Clip.rest(skeleton).rotations.copy()
    rot[0, w] = quat_from_axis_angle(axis, angle)
    m = skin.matrices(skeleton, rot)[0]
    zone = np.flatnonzero(np.isin(skin.parts, [e, w]) & (np.abs((skin.vertices - skeleton.centers[w]) @ axis) < 0.02)
                          & np.any((skin.joints == w) & (skin.weights > 0.2) & (skin.weights < 0.8), axis=1))
    assert len(zone) > 10

    def radius(p):
        r = p - skeleton.centers[w]
        return np.linalg.norm(r - np.outer(r @ axis, axis), axis=1)

    out = {}
    for fn in (lbs, dqs):
        out[fn.__name__] = radius(fn(skin.vertices, skin.joints, skin.weights, m)[zone]) / radius(skin.vertices[zone])
    return out


def test_dual_quaternions_keep_the_wrist_round_where_linear_blend_collapses(skin, skeleton):
    r = _forearm_twist(skin, skeleton, np.radians(120))
    assert r["lbs"].min() < 0.75          # the candy wrapper of seed 7.1.2
    assert r["dqs"].min() > 0.97          # blending rigid motions keeps the volume
    assert r["dqs"].max() < 1.03


def test_dual_quaternions_of_rigid_transforms_round_trip(skin, skeleton):
    clip = posed_clip(skeleton, frames=2)
    m = skin.matrices(skeleton, clip.rotations, clip.root_position)
    dq = matrices_to_dual_quats(m)
    assert np.allclose(np.linalg.norm(dq[..., :4], axis=-1), 1.0)
    assert np.allclose(np.sum(dq[..., :4] * dq[..., 4:], axis=-1), 0.0, atol=1e-12)  # unit dual quaternion


def test_scaled_bones_are_refused_by_dual_quaternion_skinning(skin, skeleton):
    m = skin.matrices(skeleton, Clip.rest(skeleton).rotations)
    m[..., :3, :3] *= 1.5
    with pytest.raises(RigError, match="rigid"):
        dqs(skin.vertices, skin.joints, skin.weights, m)


def test_a_finer_skeletons_skin_follows_a_coarser_clip_by_joint_names(skeleton):
    """An LOA 2 body driven by an LOA 1 clip: the joints both have land where the clip's FK puts them."""
    from rig import humanoid
    from rig.skin_default import default_skin
    fine = default_skin(humanoid(2), vertices=3000)
    clip = posed_clip(skeleton, frames=3)
    m = fine.matrices(skeleton, clip.rotations, clip.root_position)
    joints = (m @ np.linalg.inv(fine.inverse_bind))[..., :3, 3]
    fk = clip.positions()
    shared = [n for n in skeleton.names if n in fine.skeleton]
    assert len(shared) == len(skeleton)
    got = joints[:, [fine.skeleton.index(n) for n in shared]]
    want = fk[:, [skeleton.index(n) for n in shared]]
    assert np.abs(got - want).max() < 1e-9


def test_a_skin_with_its_own_floor_root_follows_a_clip_that_turns_and_travels(skeleton):
    """Game rigs hang the hips under a floor "Root" bone that no clip drives: it must not spin the body."""
    from rig import Skeleton
    from rig.rotation import quat_from_euler, quat_mul
    from rig.skin_default import default_skin
    names = ["floor_root"] + list(skeleton.names)
    parents = [-1] + [p + 1 for p in skeleton.parents]
    parents[1] = 0
    rig = Skeleton(names, parents, np.vstack([[0.0, 0.0, 0.0], skeleton.centers]))
    body = default_skin(rig, vertices=3000)
    clip = posed_clip(skeleton, frames=3)
    yaw = quat_from_euler(np.stack([np.zeros(3), np.radians([0, 40, 80]), np.zeros(3)], 1), "XYZ")
    clip.rotations[:, 0] = quat_mul(yaw, clip.rotations[:, 0])
    m = body.matrices(skeleton, clip.rotations, clip.root_position)
    joints = (m @ np.linalg.inv(body.inverse_bind))[..., :3, 3]
    assert np.abs(joints[:, 1:] - clip.positions()).max() < 1e-9
