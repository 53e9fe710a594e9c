"""The shipped humanoid (XM430-W350s, P gain 1600 from its profile) walking in the physics twin, through the bus and
each servo's firmware loop, on simulated time: a straight walk asked at 0.2 m/s (slowed by the walk for the servos'
torque, with a note) takes its steps without falling; a turn in place and a start-stop walk do not fall and end
standing. Kept short (a few steps each): the 20-step, 5-perturbation figures are benchmarks/walk_physics.py's."""
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from retarget.drive import AnglesSource, drive
from retarget.gait.robot import RobotGait, walk_as_set
from retarget.loop import SimulatedClock
from robot.hardware import Hardware
from robot.physics_twin import physics_twin
from robot.profile import load_profile
from robot.twin import simulated_twin
from retarget.stabilizer import stabilizer_for
from tests.bodies import human_feet_humanoid_text

PROFILE = Path(__file__).resolve().parents[2] / "profiles" / "sim_humanoid.toml"


@pytest.fixture(scope="module")
def profile():
    return load_profile(PROFILE)


def _drive(profile, angles, stabilize: bool = False):
    """Drive ``angles`` on the profile's physics twin (lockstep); ``stabilize``: with its balance stabiliser."""
    clock = SimulatedClock()
    twin = simulated_twin(profile, clock=clock)
    plant, balance = physics_twin(profile, twin, clock=clock, start=angles[0])   # set down in its first pose
    hz = profile.rate_hz
    with Hardware(twin, clock=clock) as hw:
        drive(hw, AnglesSource(angles, hz), rate_hz=hz, duration=len(angles) / hz, policy=profile.safety,
              clock=clock, sleep=clock.sleep, stabilize=stabilizer_for(hw, profile, hz) if stabilize else None)
    return plant, balance


def test_a_walk_asked_at_0_2_m_s_walks_0_2_m_s_without_falling_and_clear_of_the_edges(profile):
    # as set the stance knee's torque slows it; planned again with the profile's [walk.fast] it keeps 0.2 m/s
    rw = RobotGait(profile).walk(speed=0.2, duration=8.0)
    assert "[walk.fast]" in rw.notes[0] and rw.result.timing.speed_mps == pytest.approx(0.2, abs=1e-6)
    assert rw.result.plan.steps >= 12
    plant, balance = _drive(rw.profile, rw.angles, stabilize=True)     # as drive --walk runs it
    s = balance.summary()
    assert not s["fell"]
    planned = rw.result.curves["pelvis"][-1, [0, 2]] - rw.result.curves["pelvis"][0, [0, 2]]
    assert s["distance_m"] > 0.8 * float(np.linalg.norm(planned))   # it went forward, not only rocked in place
    # the goal: the centre of pressure at least 10 mm inside the support (measured 12.3 mm on this walk,
    # 15 steps at 153 steps/min; 11.9 mm over 20 steps x 5 perturbed starts: benchmarks/walk_physics.py)
    assert s["min_cop_margin_m"] >= 0.010
    assert plant.data.xpos[1][2] > 0.8 * balance.height0        # still upright at the end


def test_smoothed_goals_keep_a_walk_further_from_the_soles_edges(profile):
    # the same walk with no stabiliser (this file's drive has none), its goals stepped at each 10 ms tick or sent
    # with the speed that reaches them in one (the shipped [robot] smooth_goals): the D gain's kick at every tick
    # rocks the stance sole toward its edge (measured: least margin 3.9 -> 10.6 mm, 5th percentile 17.1 -> 19.5)
    rw = RobotGait(walk_as_set(profile)).walk(speed=0.2, duration=6.0)     # slowed for torque, 0.144 m/s
    margins = {}
    for smooth in (False, True):
        _, balance = _drive(replace(profile, smooth_goals=smooth), rw.angles)
        assert not balance.fell
        margins[smooth] = np.array(balance.margins)
    assert margins[True].min() > margins[False].min() + 0.003
    assert np.percentile(margins[True], 5) > np.percentile(margins[False], 5) + 0.001


def test_a_turn_in_place_and_a_stop_do_not_fall(profile):
    gait = RobotGait(profile)
    for rw in (gait.walk(turn=0.5, duration=5.0), gait.walk(speed=0.05, duration=3.0)):
        plant, balance = _drive(profile, rw.angles)
        assert not balance.fell
        assert plant.data.xpos[1][2] > 0.8 * balance.height0
        _, tilt = balance.trunk()
        assert tilt < 0.3


def test_the_stance_sole_stays_flat_when_the_hip_roll_sag_is_pre_compensated(tmp_path):
    # the same walk sent without the compensation the walk adds: the stance sole rolls onto its edge (its centre
    # of pressure on the edge of a two-corner contact) for much of each single support -- on the human feet this
    # was measured on (tests.bodies); the shipped humanoid's wider soles roll far less either way (next test)
    from retarget.gait.servo_sag import sag_compensation
    from retarget.gait.zmp_walk import plan_options

    path = tmp_path / "human_feet.toml"
    path.write_text(human_feet_humanoid_text())
    profile = walk_as_set(load_profile(path))      # the walk as its [walk] settings plan it

    gait = RobotGait(profile)
    rw = gait.walk(speed=0.2, duration=7.0)        # slowed for torque to ~0.11 m/s, in 7 cm steps
    zp = gait.zmp.plan(rw.result.timing, (len(rw.angles) - 1) / profile.rate_hz, profile.rate_hz,
                       **plan_options(gait))                     # the plan the walk sent, made again
    bare = rw.angles - sag_compensation(profile, zp)
    on_edge = {}
    for name, angles in (("compensated", rw.angles), ("bare", bare)):
        plant, balance = _drive(profile, angles)
        assert not balance.fell
        on_edge[name] = float(np.mean(np.array(balance.margins) < 0.001))
    assert on_edge["compensated"] < 0.02          # measured 0.004
    assert on_edge["bare"] > 0.15                 # measured 0.25


def test_the_shipped_soles_keep_the_centre_of_pressure_off_their_edges(profile):
    # 0.12 x 0.07 m soles centred under the ankles (as OP3's): the same walk as above on the shipped humanoid
    rw = RobotGait(walk_as_set(profile)).walk(speed=0.2, duration=7.0)
    plant, balance = _drive(profile, rw.angles)
    assert not balance.fell
    margins = np.array(balance.margins)
    assert np.mean(margins < 0.001) < 0.01           # measured 0.0008 (0.004 before the set-down fix; human feet: 0.25)
    assert np.percentile(margins, 5) > 0.01          # measured 17 mm (human feet: ~7 mm)


def test_the_robot_is_set_down_gently_and_judged_once_it_stands_on_its_own(profile):
    rw = RobotGait(profile).walk(speed=0.1, duration=6.0)
    hold = np.repeat(rw.angles[:1], int(1.5 * profile.rate_hz), axis=0)
    plant, balance = _drive(profile, hold)
    assert balance.start_t is not None and plant.live_at is not None
    assert not plant.holding and not plant.data.xfrc_applied.any()      # the hand has let go
    # nothing judged while the hand held it; standing on its own, its centre of pressure well inside the feet
    judged = len(balance.margins)
    assert judged > 0
    assert balance.min_margin > 0.01
    assert plant.data.xpos[1][2] > 0.95 * balance.height0
