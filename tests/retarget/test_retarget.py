from pathlib import Path

import numpy as np
import pytest

from rig import Clip, humanoid
from rig.bvh import read_bvh
from rig.rotation import quat_from_axis_angle
from retarget import RetargetError
from retarget.retarget import Retargeter

DATA = Path(__file__).resolve().parents[1] / "rig" / "data"


def _bone_dirs(clip, a, b):
    p = clip.positions()
    s = clip.skeleton
    d = p[:, s.index(b)] - p[:, s.index(a)]
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def test_same_body_other_size_keeps_every_bone_direction():
    big, small = humanoid(1), humanoid(1, height=0.5)
    rng = np.random.default_rng(0)
    q = rng.normal(size=(20, len(big), 4))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    clip = Clip(big, q, big.centers[0] + rng.normal(scale=0.1, size=(20, 3)), 50)
    out = Retargeter(big, small)(clip)
    for a, b in [("l_shoulder", "l_elbow"), ("r_knee", "r_talocrural"), ("vl5", "skullbase")]:
        assert np.allclose(_bone_dirs(out, a, b), _bone_dirs(clip, a, b), atol=1e-9)
    # the root travels the source's displacement scaled by the leg-length ratio
    k = small.rest_pose_summary()["leg_length_m"] / big.rest_pose_summary()["leg_length_m"]
    assert np.allclose(out.root_position - small.centers[0], (clip.root_position - big.centers[0]) * k, atol=1e-3)


def test_a_cmu_capture_drives_an_hanim_body_bone_for_bone():
    src = read_bvh(DATA / "cmu_style.bvh")
    out = Retargeter(src.skeleton, humanoid(1))(src)
    for (sa, sb), (ta, tb) in [(("LeftUpLeg", "LeftLeg"), ("l_hip", "l_knee")),
                               (("LeftArm", "LeftForeArm"), ("l_shoulder", "l_elbow"))]:
        assert np.allclose(_bone_dirs(out, ta, tb), _bone_dirs(src, sa, sb), atol=1e-9)


def test_ik_limbs_put_the_scaled_wrist_where_the_source_has_it():
    puppet, robot = humanoid(1, height=0.9), humanoid(1, height=0.5)
    s = puppet
    f = 30
    q = np.tile([1.0, 0, 0, 0], (f, len(s), 1))
    t = np.linspace(0, 1, f)
    q[:, s.index("l_shoulder")] = quat_from_axis_angle([0, 0, 1], 0.2 + 1.2 * t)  # raise sideways
    q[:, s.index("l_elbow")] = quat_from_axis_angle([1, 0, 0], -0.3 - 1.0 * t)  # and bend the elbow
    clip = Clip(s, q, np.broadcast_to(s.centers[0], (f, 3)), 30)
    out = Retargeter(puppet, robot, ik_limbs=("l_arm",))(clip)
    ps, pt = clip.positions(), out.positions()
    ratio = 0.5 / 0.9  # the same body scaled, so every limb scales by the height ratio
    sh_s, wr_s = s.index("l_shoulder"), s.index("l_radiocarpal")
    want = pt[:, robot.index("l_shoulder")] + (ps[:, wr_s] - ps[:, sh_s]) * ratio
    assert np.abs(pt[:, robot.index("l_radiocarpal")] - want).max() < 1e-6


def test_no_common_joint_is_a_clear_error():
    from rig import Skeleton
    alien = Skeleton(["blob", "tentacle"], [-1, 0], [[0, 0, 0], [0, 1, 0]])
    with pytest.raises(RetargetError, match="no joint of"):
        Retargeter(alien, humanoid(1))


def _rest_clip(skel, frames=1):
    return Clip(skel, np.tile([1.0, 0, 0, 0], (frames, len(skel), 1)), np.broadcast_to(skel.centers[0], (frames, 3)),
                30)


def test_a_mixamo_hips_whose_children_point_down_keeps_the_body_upright():
    from tests.retarget.mocap_clips import walk_clip

    src = walk_clip("mixamo", frames=1)
    s = src.skeleton
    kids = [c for c in range(len(s)) if s.parents[c] == 0]
    assert (s.centers[kids] - s.centers[0]).mean(axis=0)[1] < 0  # the case that folded the body over
    out = Retargeter(s, humanoid(1))(_rest_clip(s))
    p, t = out.positions()[0], out.skeleton
    assert p[t.index("skullbase"), 1] > p[t.index("humanoid_root"), 1] + 0.5
    assert p[t.index("humanoid_root"), 1] > p[t.index("l_knee"), 1] + 0.2
    # T-pose rest onto an arms-down rest: the arms go out sideways, the legs stay down
    arm = p[t.index("l_elbow")] - p[t.index("l_shoulder")]
    assert arm[0] / np.linalg.norm(arm) > 0.99


def test_a_straight_source_knee_is_the_targets_straightest_knee():
    from robot.profile import load_profile
    from tests.retarget.mocap_clips import walk_clip

    s = walk_clip("cmu", frames=1).skeleton
    # an H-Anim body can straighten its knee: the shank lines up with the thigh
    out = Retargeter(s, humanoid(1))(_rest_clip(s))
    assert np.allclose(_bone_dirs(out, "l_hip", "l_knee"), _bone_dirs(out, "l_knee", "l_talocrural"), atol=1e-9)
    # the robot's knee servo stops at the rest bend: a straight knee is its rest knee, not 18 degrees past it
    prof = load_profile("profiles/sim_humanoid.toml")
    out = Retargeter(s, prof.skeleton, profile=prof)(_rest_clip(s))
    k = prof.skeleton.index("l_knee")
    assert np.allclose(np.abs(out.rotations[0, k]), [1, 0, 0, 0], atol=1e-9)


def test_several_bones_fix_a_joints_turn_and_one_bone_its_direction():
    from retarget.restmap import fit_rotation
    from rig.rotation import quat_to_matrix

    r = quat_to_matrix(quat_from_axis_angle([0.3, 1.0, -0.2], 0.8))
    a = np.array([[0.1, -1, 0], [-0.1, -1, 0], [0, 1, -0.2]])
    assert np.allclose(fit_rotation(a, a @ r.T), r, atol=1e-12)
    one = fit_rotation(a[:1], a[:1] @ r.T)
    d = a[0] / np.linalg.norm(a[0])
    assert np.allclose(one @ d, r @ d, atol=1e-12)
