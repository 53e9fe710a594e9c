"""The stabiliser's sole levelling (retarget.stabilizer, ``[walk] stabilizer_level``) and the legs' FK it runs on
(retarget.leg_chains): a foot in the air whose sole the servos hold rolled off the plan is turned back level before
it lands; a foot on the ground is left alone; the fast FK is the skeleton's FK."""
from pathlib import Path

import numpy as np
import pytest

from retarget.leg_chains import LegChains, roll
from retarget.stabilizer import LEVEL_FADE, Settings, Stabilizer
from rig.fk import world_rotations_translations
from rig.rotation import quat_to_matrix
from robot.actuation import actuator_to_joint_rotations
from robot.profile import load_profile

PROFILE = Path(__file__).resolve().parents[2] / "profiles" / "sim_humanoid.toml"


@pytest.fixture(scope="module")
def profile():
    return load_profile(PROFILE)


def test_the_legs_fk_is_the_skeletons(profile):
    sk = profile.skeleton
    chains = LegChains(profile)
    lower, upper = profile.limits
    names = [s.name for s in sk.sites]
    parent = sk.parents[sk.index("l_hip")]
    for pose in np.random.default_rng(3).uniform(lower, upper, (5, len(lower))):
        rot = actuator_to_joint_rotations(profile, pose[None])
        wr, wt = world_rotations_translations(sk, quat_to_matrix(rot), np.zeros((1, 3)))
        base_r, base_t = wr[0, parent], wt[0, parent]
        feet, low = chains.feet(pose)
        for leg, side in enumerate("lr"):
            assert feet[leg] == pytest.approx(base_r.T @ wr[0, sk.index(f"{side}_talocrural")], abs=1e-12)
            heights = []
            for n in (f"{side}_heel", f"{side}_toe_tip"):
                s = sk.sites[names.index(n)]
                heights.append((base_r.T @ (wt[0, s.joint] + wr[0, s.joint] @ s.offset - base_t))[1])
            assert low[leg] == pytest.approx(min(heights), abs=1e-12)


class _Group:
    def __init__(self, profile):
        self.lower, self.upper = profile.limits

    def read_effort(self, which):
        return np.zeros(len(which))


def _index(profile, name):
    return [a.name for a in profile.actuators].index(name)


def _lifted_left(profile) -> np.ndarray:
    """A pose with the left foot 2-3 cm up, its sole parallel to the right one."""
    pose = np.zeros(len(profile.actuators))
    pose[_index(profile, "l_hip_pitch")] = -0.4
    pose[_index(profile, "l_knee")] = 0.8
    pose[_index(profile, "l_ankle_pitch")] = -0.4
    return pose


def test_a_lifted_sole_held_rolled_is_turned_back_level_and_a_grounded_one_is_left_alone(profile):
    stab = Stabilizer(_Group(profile), profile, Settings(gain=0.0, knee=0.0, level=1.0))
    chains = LegChains(profile)
    plan = _lifted_left(profile)
    feet, low = chains.feet(plan)
    assert low[0] - low[1] > 0.01 and abs(roll(feet[0], feet[1])) < 1e-9
    roll_l, roll_r = _index(profile, "l_ankle_roll"), _index(profile, "r_ankle_roll")
    sag = 0.03                                # the left ankle roll servo holds its sole 0.03 rad off its goal
    out = plan.copy()
    for _ in range(60):                       # servos that reach their goals but for that offset
        present = out.copy()
        present[roll_l] += sag
        stab.observe(present)
        out = stab(0.0, plan)
    seen, _ = chains.feet(present)
    assert abs(roll(seen[0], seen[1])) < 0.002            # read back level again (it was 0.03 rad off)
    assert out[roll_l] == pytest.approx(plan[roll_l] - sag, abs=0.002)
    assert out[roll_r] == plan[roll_r]                        # the standing foot untouched
    others = np.setdiff1d(np.arange(len(plan)), [roll_l])
    assert np.array_equal(out[others], plan[others])
    # planned on the ground again: the correction fades back to the plan within a few LEVEL_FADE
    stand = np.zeros(len(profile.actuators))
    steps = int(4 * LEVEL_FADE * profile.rate_hz)
    for _ in range(steps):
        stab.observe(stand)
        out = stab(0.0, stand)
    assert abs(out[roll_l]) < 0.1 * sag


def test_a_level_share_out_of_range_is_refused_with_file_and_line(tmp_path):
    from robot.errors import RobotError

    text = PROFILE.read_text().replace("\n[walk]\n", "\n[walk]\nstabilizer_level = 1.5\n")
    path = tmp_path / "robot.toml"
    path.write_text(text)
    with pytest.raises(RobotError) as e:
        load_profile(path)
    assert "walk.stabilizer_level" in str(e.value) and f"{path.name}:" in str(e.value)
