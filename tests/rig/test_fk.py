import numpy as np

from rig import Clip, Pose, forward_kinematics, humanoid, joint_positions, site_positions
from rig.rotation import quat_from_axis_angle, quat_identity


def test_rest_pose_reproduces_the_centres_for_every_level():
    for loa in (0, 1, 2):
        s = humanoid(loa)
        p = joint_positions(s, quat_identity(4, len(s)))
        assert p.shape == (4, len(s), 3)
        assert np.allclose(p, s.centers[None], atol=1e-15)
        w = forward_kinematics(s, quat_identity(1, len(s)))
        assert np.allclose(w[0, :, :3, :3], np.eye(3)) and np.allclose(w[0, :, :3, 3], s.centers)


def test_shoulder_abduction_by_hand():
    """Left arm raised 90 degrees sideways (about +Z): the elbow and wrist swing out to +X at shoulder height."""
    s = humanoid(1)
    pose = Pose.rest(s)
    pose.rotations[s.index("l_shoulder")] = quat_from_axis_angle([0, 0, 1], np.pi / 2)
    p = pose.positions()
    sh = np.array([0.2029, 1.4376, -0.0387])
    # Rz(90) maps (x, y, z) -> (-y, x, z); elbow offset from shoulder is (-0.0015, -0.3019, -0.0295)
    assert np.allclose(p[s.index("l_elbow")], sh + [0.3019, -0.0015, -0.0295], atol=1e-12)
    # wrist offset from shoulder is (-0.0045, -0.5713, -0.0196)
    assert np.allclose(p[s.index("l_radiocarpal")], sh + [0.5713, -0.0045, -0.0196], atol=1e-12)
    # nothing else moved
    others = [i for i, n in enumerate(s.names) if n not in ("l_elbow", "l_radiocarpal")]
    assert np.allclose(p[others], s.centers[others])


def test_knee_flexion_moves_the_ankle_backwards_and_rotations_compose():
    s = humanoid(1)
    pose = Pose.rest(s)
    pose.rotations[s.index("l_knee")] = quat_from_axis_angle([1, 0, 0], np.pi / 2)  # +x is knee flexion
    pose.rotations[0] = quat_from_axis_angle([0, 1, 0], np.pi)  # the whole body turned to face -Z
    pose.root_position = np.array([1.0, 0.824, 2.0])
    p = pose.positions()
    root_c = s.centers[0]
    knee_rel = np.array([0.1040, 0.4867, 0.0308]) - root_c
    # Rx(90) maps (x, y, z) -> (x, -z, y); ankle offset from knee is (0.0061, -0.4211, -0.1044)
    ankle_rel = knee_rel + np.array([0.0061, 0.1044, -0.4211])
    ry180 = np.diag([-1.0, 1.0, -1.0])
    assert np.allclose(p[s.index("l_knee")], pose.root_position + ry180 @ knee_rel, atol=1e-12)
    assert np.allclose(p[s.index("l_talocrural")], pose.root_position + ry180 @ ankle_rel, atol=1e-12)
    # facing -Z, the flexed shank points toward +Z (behind the body)
    assert p[s.index("l_talocrural"), 2] > p[s.index("l_knee"), 2] + 0.4


def test_batches_equal_frame_by_frame_and_matrices_equal_quaternions():
    s = humanoid(2)
    rng = np.random.default_rng(3)
    q = rng.normal(size=(6, len(s), 4))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    root = rng.normal(size=(6, 3))
    batch = forward_kinematics(s, q, root)
    for f in range(6):
        assert np.allclose(forward_kinematics(s, q[f], root[f])[0], batch[f])
    from rig.rotation import quat_to_matrix
    assert np.allclose(forward_kinematics(s, quat_to_matrix(q), root), batch)


def test_sites_follow_their_joints():
    s = humanoid(1)
    clip = Clip.rest(s, 2)
    clip.rotations[1, s.index("l_shoulder")] = quat_from_axis_angle([0, 0, 1], np.pi)  # arm straight up
    sp = clip.site_positions()
    names = [x.name for x in s.sites]
    tip = names.index("l_hand_tip")
    assert np.allclose(sp[0], s.site_positions())
    assert sp[1, tip, 1] > 1.9  # the hand tip is above the head
    assert np.allclose(site_positions(s, clip.rotations)[1], sp[1])
