"""Motion capture in the conventions of real files (Mixamo, CMU, Biovision, Bandai-Namco, MakeHuman from Blender)
retargeted onto the shipped robot: the body stays upright, the feet stay on the floor without sliding, and no
servo is asked past its range by more than the report says."""
import numpy as np
import pytest

from rig.bvh import format_bvh, parse_bvh
from rig.rotation import axis_quat, quat_mul
from robot.actuation import joint_to_actuator_angles
from robot.profile import load_profile
from retarget.feet import runs
from retarget.grounding import LEGS, foot_points
from retarget.mocap import retarget_mocap

from .mocap_clips import walk_clip

PROFILE = load_profile("profiles/sim_humanoid.toml")
#: horizontal slide (m) of a sole point that stays on the floor from one stance frame to the next; the robot is
#: 0.5 m tall, so this is a tenth of a millimetre
SLIP = 1e-4
CONVENTIONS = ["mixamo", "cmu", "biovision", "bandai", "makehuman"]


def feet_figures(clip):
    """(max stance slip m, lowest foot point m) of a clip on the robot's skeleton: a sole point within 1 mm of the
    floor in two consecutive frames must not move sideways between them."""
    w = clip.world()
    slip, lowest = 0.0, np.inf
    for _, _, ankle in LEGS.values():
        a = clip.skeleton.index(ankle)
        p = w[:, a, None, :3, 3] + np.einsum("fab,pb->fpa", w[:, a, :3, :3], foot_points(clip.skeleton, a))
        lowest = min(lowest, float(p[..., 1].min()))
        on = p[..., 1] < 1e-3
        both = on[1:] & on[:-1]
        step = np.linalg.norm(np.diff(p[..., [0, 2]], axis=0), axis=-1)
        slip = max(slip, float(step[both].max(initial=0.0)))
    return slip, lowest


def _through_a_file(clip):
    return parse_bvh(format_bvh(clip), f"{clip.skeleton.name}.bvh")


@pytest.fixture(scope="module", params=CONVENTIONS)
def retargeted(request):
    name = request.param
    src = _through_a_file(walk_clip(name, calibration=(name == "mixamo")))
    out, angles, report = retarget_mocap(src, PROFILE)
    return name, src, out, angles, report


def test_each_convention_is_recognised_whole(retargeted):
    name, src, _, _, report = retargeted
    assert report["names"]["convention"] == name
    assert report["names"]["matched_on_robot"] == 12  # root, hips, knees, ankles, shoulders, elbows, skullbase
    assert report["up_axis"] == ("z" if name == "makehuman" else "y")


def test_the_body_stands_upright_and_walks_forward(retargeted):
    _, _, out, _, _ = retargeted
    p = out.positions()
    s = out.skeleton
    head, root, ankle = p[:, s.index("skullbase")], p[:, s.index("humanoid_root")], p[:, s.index("l_talocrural")]
    assert np.all(head[:, 1] > root[:, 1] + 0.1) and np.all(root[:, 1] > ankle[:, 1] + 0.1)
    assert out.root_position[-1, 2] - out.root_position[0, 2] > 0.5  # 2.4 m of human walk, scaled to the robot
    # the T-pose arms come down to the robot's arms-down rest, within 25 degrees
    arm = p[:, s.index("l_elbow")] - p[:, s.index("l_shoulder")]
    assert np.all(arm[:, 1] / np.linalg.norm(arm, axis=1) < -np.cos(np.radians(25)))


def test_feet_stay_on_the_floor_without_sliding(retargeted):
    _, _, out, _, report = retargeted
    slip, lowest = feet_figures(out)
    assert slip < SLIP
    assert lowest > -1e-6
    for leg in ("l_leg", "r_leg"):  # 60 % of a cycle in stance; the detector may take a frame or two either side
        f = report["feet"][leg]
        assert 0.5 < f["stance_frames"] / report["frames"] < 0.8
        assert f["frames_outside_limits"] == 0 and f["max_foot_error_m"] < 1e-6


def test_no_servo_is_asked_past_its_range_by_more_than_the_report_says(retargeted):
    _, _, out, angles, report = retargeted
    assert np.allclose(joint_to_actuator_angles(PROFILE, out.rotations), angles, atol=1e-9)
    lo, hi = PROFILE.limits
    excess = np.degrees(np.maximum(np.maximum(lo - angles, angles - hi), 0.0))
    left = report["clamps_left"]
    assert excess.max() <= left["max_deg"] + 1e-3
    for k, a in enumerate(PROFILE.actuators):
        assert excess[:, k].max() <= left["actuators"].get(a.name, {"max_deg": 0.0})["max_deg"] + 1e-3
    assert left["fraction_of_frames"] <= report["clamps_before"]["fraction_of_frames"]


def test_a_calibration_first_frame_is_dropped_and_reported(retargeted):
    name, src, out, _, report = retargeted
    dropped = report["frames_dropped"]["frames"]
    assert dropped == ([0] if name == "mixamo" else [])
    assert out.frames == src.frames - len(dropped)


def test_a_straight_human_leg_is_the_robots_rest_knee_not_a_clamp():
    src = _through_a_file(walk_clip("cmu", frames=20, still=True))
    out, angles, report = retarget_mocap(src, PROFILE)
    knees = [k for k, a in enumerate(PROFILE.actuators) if a.joint.endswith("_knee")]
    # the old mapping asked -18 degrees (the robot's rest bend undone) and clamped; now the knees sit at the
    # servo's zero, within the degree the two bodies' off-centre spines (H-Anim's is 3 mm to the left) tilt it
    assert np.all(angles[:, knees] > -1e-9) and angles[:, knees].max() < np.radians(1.0)
    assert report["clamps_left"]["fraction_of_frames"] == 0.0
    slip, lowest = feet_figures(out)
    assert slip < SLIP and lowest > -1e-6


def test_a_z_up_file_read_as_y_up_lies_down_and_the_report_shows_it():
    src = _through_a_file(walk_clip("makehuman", frames=30))
    _, _, report = retarget_mocap(src, PROFILE, up="y")
    assert report["up_axis"] == "y" and report["clamps_left"]["max_deg"] > 20


def test_an_arm_past_its_shoulder_stop_is_re_solved_inside_the_limits_and_the_miss_reported():
    src = walk_clip("cmu", frames=20, still=True)
    s = src.skeleton
    j = s.index("LeftArm")
    # the upper arm swings behind the back, 23 degrees past the robot's shoulder pitch stop at the end
    src.rotations[:, j] = quat_mul(axis_quat(0, np.linspace(0.6, 1.5, 20)), src.rotations[:, j])
    out, angles, report = retarget_mocap(_through_a_file(src), PROFILE)
    before = report["clamps_before"]["actuators"]["l_shoulder_pitch"]
    assert before["frames"] > 5 and before["max_deg"] > 20
    arm = report["arms"]["l_arm"]
    assert arm["frames_resolved"] == before["frames"]
    assert "l_shoulder_pitch" not in report["clamps_left"]["actuators"]
    lo, hi = PROFILE.limits
    assert np.all((angles >= lo - 1e-9) & (angles <= hi + 1e-9))
    assert 0.05 < arm["max_hand_error_m"] < 0.25  # the hand cannot reach behind the back: said, not hidden
