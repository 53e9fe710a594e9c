"""Name conventions of real motion files: each is recognised whole, and the one word that means different joints
in different conventions (LeftShoulder) lands on the right joint."""
import pytest

from rig import namemaps

BIOVISION = ["Hips", "LeftHip", "LeftKnee", "LeftAnkle", "RightHip", "RightKnee", "RightAnkle", "Chest", "LeftCollar",
             "LeftShoulder", "LeftElbow", "LeftWrist", "RightCollar", "RightShoulder", "RightElbow", "RightWrist",
             "Neck", "Head"]
UPLOW = ["Hips", "LeftUpLeg", "LeftLowLeg", "LeftFoot", "RightUpLeg", "RightLowLeg", "RightFoot", "Chest",
         "LeftCollar", "LeftUpArm", "LeftLowArm", "LeftHand", "RightCollar", "RightUpArm", "RightLowArm", "RightHand",
         "Neck", "Head"]
BANDAI = ["joint_Root", "Hips", "Spine", "Chest", "Neck", "Head", "Shoulder_L", "UpperArm_L", "LowerArm_L", "Hand_L",
          "Shoulder_R", "UpperArm_R", "LowerArm_R", "Hand_R", "UpperLeg_L", "LowerLeg_L", "Foot_L", "Toes_L",
          "UpperLeg_R", "LowerLeg_R", "Foot_R", "Toes_R"]
MAKEHUMAN = ["root", "spine05", "spine04", "spine03", "spine02", "spine01", "neck01", "neck02", "neck03", "head",
             "clavicle.L", "shoulder01.L", "upperarm01.L", "upperarm02.L", "lowerarm01.L", "lowerarm02.L", "wrist.L",
             "pelvis.L", "upperleg01.L", "upperleg02.L", "lowerleg01.L", "lowerleg02.L", "foot.L", "toe1-1.L"]


@pytest.mark.parametrize("names, kind, missing", [(BIOVISION, "biovision", 0), (UPLOW, "uplow", 0),
                                                  (BANDAI, "bandai", 1), (MAKEHUMAN, "makehuman", 6)])
def test_each_convention_is_detected_with_its_coverage(names, kind, missing):
    got, m = namemaps.detect(names)
    assert got == kind
    assert len(m) == len(names) - missing  # joint_Root, the four twist bones, pelvis.L, neck03 stay unmapped
    cov = namemaps.coverage(names)
    assert next(iter(cov)) == kind and cov[kind] == len(m)
    assert all(cov[k] < cov[kind] for k in cov if k != kind)


def test_left_shoulder_is_the_shoulder_in_biovision_and_the_clavicle_in_cmu():
    bio = namemaps.detect(BIOVISION)[1]
    assert bio["LeftShoulder"] == "l_shoulder" and bio["LeftCollar"] == "l_sternoclavicular"
    assert bio["LeftElbow"] == "l_elbow" and bio["LeftAnkle"] == "l_talocrural"
    assert namemaps.BUILTIN["cmu"]["LeftShoulder"] == "l_sternoclavicular"


def test_the_other_conventions_land_on_the_limb_joints():
    up = namemaps.detect(UPLOW)[1]
    assert (up["LeftUpArm"], up["LeftLowArm"], up["LeftLowLeg"]) == ("l_shoulder", "l_elbow", "l_knee")
    bandai = namemaps.detect(BANDAI)[1]
    assert (bandai["UpperLeg_L"], bandai["LowerArm_R"], bandai["Toes_L"]) == ("l_hip", "r_elbow",
                                                                              "l_metatarsophalangeal")
    mh = namemaps.detect(MAKEHUMAN)[1]
    assert (mh["upperleg01.L"], mh["lowerarm01.L"], mh["root"]) == ("l_hip", "l_elbow", "humanoid_root")
    assert "upperarm02.L" not in mh  # a twist bone
