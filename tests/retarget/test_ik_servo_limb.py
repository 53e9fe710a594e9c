"""Servo limbs: reduced-DOF legs and arms on a profile's actuators, solved exactly within the servo limits."""
from pathlib import Path

import numpy as np
import pytest

from rig import forward_kinematics
from robot.profile import load_profile
from rig.rotation import axis_matrix, quat_identity
from retarget import RetargetError
from retarget.ik import ServoLimb


# every test here runs on both backends: the compiled kernel and the numpy reference path
pytestmark = pytest.mark.usefixtures("both_backends")


PROFILES = Path(__file__).resolve().parents[2] / "profiles"
HUMANOID = load_profile(PROFILES / "sim_humanoid.toml")


def _limits(limb):
    return np.array([a.lower for a in limb.actuators]), np.array([a.upper for a in limb.actuators])


def _random_servo_poses(limb, n, rng):
    lo, hi = _limits(limb)
    return rng.uniform(lo, hi, (n, len(lo)))


@pytest.mark.parametrize("side", ["l", "r"])
def test_six_dof_leg_reaches_foot_position_and_orientation(side):
    rng = np.random.default_rng(1)
    leg = ServoLimb(HUMANOID, f"{side}_hip", f"{side}_knee", f"{side}_ankle")
    assert leg.actuator_names == [f"{side}_hip_yaw", f"{side}_hip_roll", f"{side}_hip_pitch", f"{side}_knee",
                                  f"{side}_ankle_pitch", f"{side}_ankle_roll"]
    x0 = _random_servo_poses(leg, 3000, rng)
    foot, ori = leg.forward_actuators(x0), leg.end_rotation(x0)
    q, info = leg.solve(foot, ori)
    assert np.all(info.ok)
    got = info.actuators
    assert np.abs(leg.forward_actuators(got) - foot).max() < 1e-9
    assert np.abs(leg.end_rotation(got) - ori).max() < 1e-9
    lo, hi = _limits(leg)
    assert np.all((got >= lo - 1e-12) & (got <= hi + 1e-12))
    # the servo angles and the rig rotations describe the same pose
    assert np.abs(leg.forward(q) - foot).max() < 1e-9


def test_servo_axis_order_is_the_profile_order_and_matches_rig_fk():
    rng = np.random.default_rng(2)
    leg = ServoLimb(HUMANOID, "l_hip", "l_knee", "l_ankle")
    x = _random_servo_poses(leg, 20, rng)
    sk = HUMANOID.skeleton
    full = quat_identity(20, len(sk))
    full[:, leg.joints] = leg.rotations(x)
    world = forward_kinematics(sk, full)
    # hip yaw, roll, pitch about y, z, x, composed in that order; ankle pitch then roll
    hip = axis_matrix(1, x[:, 0]) @ axis_matrix(2, x[:, 1]) @ axis_matrix(0, x[:, 2])
    ankle = axis_matrix(0, x[:, 4]) @ axis_matrix(2, x[:, 5])
    base = world[:, sk.index("sacroiliac"), :3, :3]
    assert np.allclose(world[:, sk.index("l_hip"), :3, :3], base @ hip, atol=1e-12)
    end = hip @ axis_matrix(0, x[:, 3]) @ ankle
    assert np.allclose(world[:, sk.index("l_talocrural"), :3, :3], base @ end, atol=1e-12)
    assert np.allclose(leg.forward_actuators(x, world[:, sk.index("sacroiliac")]),
                       world[:, sk.index("l_talocrural"), :3, 3], atol=1e-12)


@pytest.mark.parametrize("side", ["l", "r"])
def test_three_dof_arm_reaches_hand_positions_within_servo_limits(side):
    rng = np.random.default_rng(3)
    arm = ServoLimb(HUMANOID, f"{side}_shoulder", f"{side}_elbow", f"{side}_wrist")
    x0 = _random_servo_poses(arm, 3000, rng)
    hand = arm.forward_actuators(x0)
    _, info = arm.solve(hand)
    assert np.all(info.ok)
    assert np.abs(arm.forward_actuators(info.actuators) - hand).max() < 1e-9
    with pytest.raises(RetargetError, match="orientation needs at least two"):
        arm.solve(hand, np.eye(3))


def test_servo_limits_hold_for_random_targets_and_misses_are_flagged():
    rng = np.random.default_rng(4)
    leg = ServoLimb(HUMANOID, "r_hip", "r_knee", "r_ankle")
    n = 20000
    reach = leg.reach[1]
    x = rng.uniform(-1.2 * reach, 1.2 * reach, (n, 3))
    ori = axis_matrix(1, rng.uniform(-1.5, 1.5, n)) @ axis_matrix(0, rng.uniform(-1.5, 1.5, n))
    for o in (None, ori):
        _, info = leg.solve(x, o)
        lo, hi = _limits(leg)
        assert np.all((info.actuators >= lo - 1e-12) & (info.actuators <= hi + 1e-12))
        assert not np.any(np.isnan(info.actuators))
        assert 0 < info.ok.mean() < 1
        ok = info.ok
        assert np.abs(leg.forward_actuators(info.actuators[ok]) - x[ok]).max() < 1e-9


def _arm_profile(tmp_path, shoulder, wrist, flip=False):
    """A one-arm profile: shoulder axes, elbow about x, wrist axes (each a list of (axis, lower, upper))."""
    lines = ['[robot]\nname = "arm"\n', '[body]\nloa = 1\nheight = 0.6\n',
             '[buses.b]\nport = "sim://dynamixel2"\nprotocol = "dynamixel2"\n']
    joints = [("l_shoulder", shoulder), ("l_elbow", [("-x" if flip else "x",) + ((0.0, 2.4) if flip else (-2.4, 0.0))]),
              ("l_radiocarpal", wrist)]
    k = 0
    for joint, axes in joints:
        for ax, lo, hi in axes:
            k += 1
            lines.append(f'[actuators.a{k}]\nbus = "b"\nid = {k}\njoint = "{joint}"\naxis = "{ax}"\n'
                         f'lower = {lo}\nupper = {hi}\n')
    p = tmp_path / "arm.toml"
    p.write_text("\n".join(lines))
    return load_profile(p)


def test_five_and_four_dof_arms_and_negated_axes(tmp_path):
    rng = np.random.default_rng(5)
    five = _arm_profile(tmp_path, [("x", -3.0, 1.0), ("z", -0.2, 2.5), ("y", -1.5, 1.5)], [("x", -1.2, 1.2)])
    four = _arm_profile(tmp_path, [("-x", -1.0, 3.0), ("z", -0.2, 2.5)], [("-y", -1.0, 1.0)], flip=True)
    for prof, n_act in ((five, 5), (four, 4)):
        arm = ServoLimb(prof, "l_shoulder", "l_elbow", "l_wrist")
        assert len(arm.actuator_names) == n_act
        x0 = _random_servo_poses(arm, 2000, rng)
        hand = arm.forward_actuators(x0)
        _, info = arm.solve(hand)
        assert np.all(info.ok)
        assert np.abs(arm.forward_actuators(info.actuators) - hand).max() < 1e-9
        lo, hi = _limits(arm)
        assert np.all((info.actuators >= lo - 1e-12) & (info.actuators <= hi + 1e-12))


def test_a_profile_without_a_hinge_is_refused(tmp_path):
    prof = _arm_profile(tmp_path, [("x", -3.0, 1.0), ("z", -0.2, 2.5)], [])
    with pytest.raises(RetargetError, match="l_radiocarpal has 0 actuators|needs"):
        ServoLimb(prof, "l_shoulder", "l_radiocarpal", "l_elbow")
    with pytest.raises(RetargetError, match="l_elbow has 1 actuators"):
        ServoLimb(prof, "l_elbow", "l_shoulder", "l_radiocarpal")
