from pathlib import Path

import numpy as np
import pytest

from robot.profile import load_profile
from rig.rotation import quat_from_axis_angle, quat_to_matrix
from robot.actuation import actuator_clip, actuator_to_joint_rotations, joint_to_actuator_angles

PROFILES = Path(__file__).resolve().parents[2] / "profiles"


@pytest.fixture(scope="module")
def humanoid_profile():
    return load_profile(PROFILES / "sim_humanoid.toml")


def test_actuator_angles_round_trip_through_joint_rotations(humanoid_profile):
    p = humanoid_profile
    rng = np.random.default_rng(0)
    lo, hi = p.limits
    angles = rng.uniform(np.maximum(lo, -1.2), np.minimum(hi, 1.2), (200, len(p.actuators)))
    q = actuator_to_joint_rotations(p, angles)
    assert np.allclose(joint_to_actuator_angles(p, q), angles, atol=1e-9)


def test_hip_servos_compose_yaw_roll_pitch_in_profile_order(humanoid_profile):
    p = humanoid_profile
    names = [a.name for a in p.actuators]
    angles = np.zeros((1, len(names)))
    angles[0, names.index("l_hip_yaw")] = 0.3
    angles[0, names.index("l_hip_roll")] = 0.2
    angles[0, names.index("l_hip_pitch")] = -0.5
    q = actuator_to_joint_rotations(p, angles)[0, p.skeleton.index("l_hip")]
    ry = quat_to_matrix(quat_from_axis_angle([0, 1, 0], 0.3))
    rz = quat_to_matrix(quat_from_axis_angle([0, 0, 1], 0.2))
    rx = quat_to_matrix(quat_from_axis_angle([1, 0, 0], -0.5))
    assert np.allclose(quat_to_matrix(q), ry @ rz @ rx)


def test_a_knee_servo_reads_the_twist_about_its_axis(humanoid_profile):
    p = humanoid_profile
    s = p.skeleton
    q = np.tile([1.0, 0, 0, 0], (1, len(s), 1))
    q[0, s.index("l_knee")] = quat_from_axis_angle([1, 0, 0], 1.1)
    a = joint_to_actuator_angles(p, q)[0]
    assert a[[x.name for x in p.actuators].index("l_knee")] == pytest.approx(1.1)


def test_puppet_encoder_angles_pose_its_skeleton():
    arm = load_profile(PROFILES / "sim_puppet_arm.toml")
    names = [a.name for a in arm.actuators]
    angles = np.zeros((2, len(names)))
    angles[1, names.index("shoulder_roll")] = np.pi / 2  # arm raised sideways
    clip = actuator_clip(arm, angles, rate=100)
    s = arm.skeleton
    pos = clip.positions()
    sh, wr = s.index("l_shoulder"), s.index("l_radiocarpal")
    assert pos[0, wr, 1] < pos[0, sh, 1] - 0.2
    assert abs(pos[1, wr, 1] - pos[1, sh, 1]) < 0.01 and pos[1, wr, 0] > pos[1, sh, 0] + 0.2
