import numpy as np
import pytest

from rig import RigError, humanoid

# ISO/IEC 19774 standard joint centres (Badler 89-71 data), left side; the right side mirrors x.
STANDARD = {
    "humanoid_root": (0, 0.824, 0.0277), "sacroiliac": (0, 0.9149, 0.0016), "l_hip": (0.0961, 0.9124, -0.0001),
    "l_knee": (0.1040, 0.4867, 0.0308), "l_talocrural": (0.1101, 0.0656, -0.0736),
    "l_metatarsophalangeal": (0.1086, 0.0001, 0.0368), "vl5": (0.0028, 1.0568, -0.0776),
    "skullbase": (0.0044, 1.6209, 0.0236), "l_shoulder": (0.2029, 1.4376, -0.0387),
    "l_elbow": (0.2014, 1.1357, -0.0682), "l_radiocarpal": (0.1984, 0.8663, -0.0583),
}
LOA1_NAMES = {"humanoid_root", "sacroiliac", "vl5", "skullbase"} | {
    f"{s}_{j}" for s in "lr" for j in ("hip", "knee", "talocrural", "metatarsophalangeal", "shoulder", "elbow",
                                       "radiocarpal")}


def test_loa1_has_the_18_hanim_joints_with_standard_centres():
    s = humanoid(1)
    assert len(s) == 18 and set(s.names) == LOA1_NAMES
    for name, c in STANDARD.items():
        assert np.allclose(s.centers[s.index(name)], c, atol=1e-12), name
        if name.startswith("l_"):
            r = s.centers[s.index("r_" + name[2:])]
            assert np.allclose(r, (-c[0], c[1], c[2]), atol=1e-12)


def test_loa1_hierarchy_is_the_hanim_one():
    s = humanoid(1)
    assert s.parent_name("humanoid_root") is None
    assert s.chain("humanoid_root", "l_metatarsophalangeal") == s.indices(
        ["humanoid_root", "sacroiliac", "l_hip", "l_knee", "l_talocrural", "l_metatarsophalangeal"]).tolist()
    assert s.chain("humanoid_root", "r_radiocarpal") == s.indices(
        ["humanoid_root", "vl5", "r_shoulder", "r_elbow", "r_radiocarpal"]).tolist()
    assert s.parent_name("skullbase") == "vl5"


def test_loa2_has_71_joints_with_spine_clavicles_and_hands():
    s = humanoid(2)
    assert len(s) == 71
    assert np.all(s.parents[1:] < np.arange(1, 71))
    for name in ("vl3", "vl1", "vt10", "vt6", "vt1", "vc4", "vc2", "l_sternoclavicular", "r_acromioclavicular",
                 "l_carpometacarpal_1", "r_metacarpophalangeal_5", "l_carpal_interphalangeal_1",
                 "r_carpal_proximal_interphalangeal_2", "l_carpal_distal_interphalangeal_5",
                 "l_tarsometatarsal", "r_tarsal_interphalangeal"):
        assert name in s, name
    assert s.parent_name("l_sternoclavicular") == "vt1"
    assert s.parent_name("skullbase") == "vc2"
    # the tabled centres stay where the standard puts them
    for name, c in STANDARD.items():
        assert np.allclose(s.centers[s.index(name)], c)


def test_loa0_is_the_root_alone():
    s = humanoid(0)
    assert s.names == ["humanoid_root"]


def test_hanim_1x_names_are_aliases():
    s = humanoid(1)
    for old, new in [("HumanoidRoot", "humanoid_root"), ("l_ankle", "l_talocrural"), ("r_wrist", "r_radiocarpal"),
                     ("l_midtarsal", "l_metatarsophalangeal")]:
        assert s.index(old) == s.index(new)
        assert old in s
    s2 = humanoid(2)
    assert s2.index("l_index1") == s2.index("l_metacarpophalangeal_2")


def test_unknown_joint_names_the_joint_and_suggests():
    with pytest.raises(RigError, match=r"unknown joint 'l_knea'.*did you mean l_knee"):
        humanoid(1).index("l_knea")


def test_scaling_to_a_body_height():
    s = humanoid(1, height=0.5)
    assert s.height == pytest.approx(0.5)
    full = humanoid(1)
    assert s.rest_pose_summary()["leg_length_m"] == pytest.approx(full.rest_pose_summary()["leg_length_m"] * 0.5 /
                                                                  full.height, abs=1e-4)
    with pytest.raises(RigError, match="positive"):
        full.scaled(-1)


def test_unsupported_level_of_articulation_is_a_clear_error():
    with pytest.raises(RigError, match="level of articulation 3 is not built in"):
        humanoid(3)


def test_right_side_limits_mirror_the_left():
    s = humanoid(1)
    l, r = s.index("l_hip"), s.index("r_hip")
    assert np.allclose(s.lower[r], [s.lower[l, 0], -s.upper[l, 1], -s.upper[l, 2]])
    assert np.allclose(s.upper[r], [s.upper[l, 0], -s.lower[l, 1], -s.lower[l, 2]])
    k = s.index("l_knee")
    assert s.upper[k, 0] > 2.0 and s.upper[k, 1] == s.lower[k, 1] == 0  # a hinge that flexes far


def test_the_knee_can_straighten_the_leg_and_no_further():
    """The standard centres leave the knee about 18 degrees bent at rest; its lower limit is exactly straight."""
    from rig import Pose
    from rig.rotation import quat_from_axis_angle

    s = humanoid(1)
    for side in "lr":
        k = s.index(f"{side}_knee")
        pose = Pose.rest(s)
        pose.rotations[k] = quat_from_axis_angle([1, 0, 0], s.lower[k, 0])
        p = pose.positions()
        thigh = p[k] - p[s.index(f"{side}_hip")]
        shank = p[s.index(f"{side}_talocrural")] - p[k]
        # sagittal (y-z) directions of thigh and shank coincide: a straight leg
        t, h = thigh[1:] / np.linalg.norm(thigh[1:]), shank[1:] / np.linalg.norm(shank[1:])
        assert np.allclose(t, h, atol=1e-12)
        assert np.degrees(-s.lower[k, 0]) == pytest.approx(18.08, abs=0.01)
