"""The balance stabiliser (retarget.stabilizer): what a user of a walking robot notices.

In the physics twin the shipped humanoid's soles stay off their edges with it and roll onto them without it; a
correction never puts a goal past an actuator's limit; bad [walk] values are refused with the file and line; a
robot whose ankle servos report no torque walks without it, with a note; `drive --walk` says whether it ran."""
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from marionette.cli import main
from retarget.drive import AnglesSource, drive
from retarget.errors import RetargetError
from retarget.gait.robot import RobotGait, walk_as_set
from retarget.loop import SimulatedClock
from retarget.stabilizer import Settings, Stabilizer, roll_pairs, stabilizer_for
from robot.errors import RobotError
from robot.hardware import Hardware
from robot.physics_twin import physics_twin
from robot.profile import load_profile, parse_profile
from robot.twin import simulated_twin, twin_buses

PROFILE = Path(__file__).resolve().parents[2] / "profiles" / "sim_humanoid.toml"


@pytest.fixture(scope="module")
def profile():
    return load_profile(PROFILE)


def _with_walk_keys(tmp_path, *lines) -> Path:
    text = PROFILE.read_text().replace("\n[walk]\n", "\n[walk]\n" + "".join(f"{line}\n" for line in lines))
    path = tmp_path / "robot.toml"
    path.write_text(text)
    return path


def _walk_in_twin(profile, angles, stabilized: bool):
    clock = SimulatedClock()
    twin = simulated_twin(profile, clock=clock)
    plant, balance = physics_twin(profile, twin, clock=clock, start=angles[0])
    hz = profile.rate_hz
    with Hardware(twin, clock=clock) as hw:
        stab = Stabilizer(hw, profile) if stabilized else None
        run = drive(hw, AnglesSource(angles, hz), rate_hz=hz, duration=len(angles) / hz, policy=profile.safety,
                    clock=clock, sleep=clock.sleep, stabilize=stab)
    return balance, run, stab


def test_the_stabilizer_keeps_the_stance_soles_off_their_edges_in_the_twin(profile):
    # the walk as the profile's [walk] settings plan it (never switched to [walk.fast]): slowed for torque to
    # ~0.144 m/s, 14 steps
    rw = RobotGait(walk_as_set(profile)).walk(speed=0.2, duration=10.0)
    # goals stepped at each tick (the shipped profile's smooth_goals = false): there, without the stabiliser, a
    # stance sole rolls onto its outer edge. (Smoothed goals alone keep this walk 6.7 mm off the edges; with the
    # stabiliser too, 15.9 mm, 5th percentile 26.5: RESULTS.md session 8)
    stepped = replace(profile, smooth_goals=False)
    margins, runs = {}, {}
    for on in (False, True):
        balance, run, stab = _walk_in_twin(stepped, rw.angles, on)
        assert not balance.fell
        margins[on], runs[on] = np.array(balance.margins), run
    # without it a stance sole rolls onto its outer edge (the centre of pressure on a two-corner contact; measured
    # 0.0 mm), with it the centre of pressure stays clear of every edge (measured 13.1 mm, 5th percentile 24.0 mm
    # against 18.3; the CoP over 5 ms windows, session 8; one step in five, session 7: 17.7, 24.2 against 17.0)
    assert margins[False].min() < 0.002
    assert margins[True].min() > 0.008
    assert np.percentile(margins[True], 5) > np.percentile(margins[False], 5) + 0.003
    # it moved only the hip rolls and the knees (and, levelling the soles in the air, the ankle rolls), and only by
    # a few hundredths of a radian
    diff = np.abs(runs[True].asked - np.asarray(rw.angles)[: len(runs[True].asked)])
    level = Settings.of(profile).level > 0
    moved = [k for k, a in enumerate(profile.actuators)
             if a.joint in ("l_hip", "r_hip") and a.axis == "z" or a.joint in ("l_knee", "r_knee")
             or level and a.joint in ("l_talocrural", "r_talocrural") and a.axis == "z"]
    others = np.setdiff1d(np.arange(len(profile.actuators)), moved)
    ramp = int(0.5 * profile.rate_hz)        # the supervisor's ramp-in from the present pose comes first
    assert diff[ramp:, others].max() < 1e-9
    assert 0.005 < diff[ramp:, moved].max() <= Settings().limit + 1e-9


class _Group:
    """An actuator group that reports a given torque on every actuator."""

    def __init__(self, profile, torque):
        self.lower, self.upper = profile.limits
        self.torque = torque

    def read_effort(self, which):
        return np.full(len(which), self.torque, float)


@pytest.mark.parametrize("torque", [40.0, -40.0])
def test_a_correction_never_sends_a_goal_past_a_limit(profile, torque):
    lower, upper = profile.limits
    stab = Stabilizer(_Group(profile, torque), profile, Settings(gain=20.0, limit=0.5, knee=1.0))
    moved = np.concatenate([stab.hips, stab.knees])
    assert len(stab.knees) == 2
    for goal in (np.clip(np.zeros(len(lower)), lower, upper), upper.copy(), lower.copy()):
        for _ in range(50):                  # the filtered torque settles: the largest correction asked
            out = stab(0.0, goal)
        assert np.all(out >= lower - 1e-12) and np.all(out <= upper + 1e-12)
        assert np.all(np.abs(out[moved] - goal[moved]) <= 0.5 + 1e-12)
        others = np.setdiff1d(np.arange(len(goal)), moved)
        assert np.array_equal(out[others], goal[others])
    assert stab.peak == pytest.approx(0.5)   # capped at the limit, not the 20 rad/m x 40 N·m asked


def test_through_the_bus_every_goal_sent_stays_inside_the_limits(profile):
    # the kinematic twin's ankle and knee servos loaded hard (a hand twisting them): the goals sent stay inside
    # the profile's limits
    rw = RobotGait(profile).walk(speed=0.1, duration=2.0)
    clock = SimulatedClock()
    twin = simulated_twin(profile, clock=clock)
    hz = profile.rate_hz
    with Hardware(twin, clock=clock) as hw:
        stab = Stabilizer(hw, profile, Settings(gain=20.0, limit=0.5, knee=1.0))
        buses = twin_buses(twin)
        for k in stab.read:
            a = profile.actuators[k]
            buses[a.bus].servo(a.id).external_torque = 3.0
        run = drive(hw, AnglesSource(rw.angles, hz), rate_hz=hz, duration=len(rw.angles) / hz,
                    policy=profile.safety, clock=clock, sleep=clock.sleep, stabilize=stab)
    lower, upper = profile.limits
    assert stab.peak > 0.05                               # it did correct, hard
    assert np.all(run.sent >= lower - 1e-9) and np.all(run.sent <= upper + 1e-9)
    assert stab.reads == run.stats.ticks and stab.lost == 0


@pytest.mark.parametrize("line, words", [
    ("stabilizer_gain = -1", "walk.stabilizer_gain"),
    ("stabilizer_time = 0", "walk.stabilizer_time"),
    ("stabilizer_limit = 2.0", "walk.stabilizer_limit"),
    ("stabilizer_knee = 1.5", "walk.stabilizer_knee"),
    ('stabilizer = "yes"', "walk.stabilizer must be true or false"),
])
def test_bad_stabilizer_values_are_refused_with_file_and_line(tmp_path, line, words):
    path = _with_walk_keys(tmp_path, line)
    with pytest.raises(RobotError) as e:
        load_profile(path)
    msg = str(e.value)
    want_line = path.read_text().splitlines().index(line) + 1
    assert words in msg and f"{path.name}:{want_line}" in msg


def test_the_cli_refuses_a_bad_stabilizer_value_before_anything_is_sent(tmp_path, capsys):
    path = _with_walk_keys(tmp_path, "stabilizer_gain = -1")
    code = main(["drive", str(path), "--walk", "--sim", "--lockstep", "--duration", "1", "--json"])
    err = capsys.readouterr().err
    assert code == 2 and "stabilizer_gain" in err and len(err.strip().splitlines()) == 1


def test_settings_refuse_bad_values():
    for bad in (Settings(gain=-1.0), Settings(time=0.0), Settings(limit=float("nan")), Settings(gain=float("inf")),
                Settings(knee=-0.1)):
        with pytest.raises(RetargetError):
            bad.check()


def test_servos_that_report_no_torque_walk_without_it_with_a_note(profile):
    notes = []
    assert stabilizer_for(_Group(profile, float("nan")), profile, say=notes.append) is None
    assert len(notes) == 1 and "stabiliser off" in notes[0]
    assert stabilizer_for(_Group(profile, 0.1), profile) is not None

    class AnklesOnly(_Group):           # knees on a bus that reports no torque: the roll channel runs alone
        def read_effort(self, which):
            return np.array([0.1 if profile.actuators[k].joint.endswith("talocrural") else np.nan for k in which])

    notes.clear()
    stab = stabilizer_for(AnklesOnly(profile, 0.0), profile, say=notes.append)
    assert stab is not None and len(stab.knees) == 0 and "knee" in notes[0]
    stab(0.0, np.zeros(len(profile.actuators)))
    assert stab.lost == 0


def test_a_body_without_ankle_rolls_has_nothing_to_stabilise(profile):
    text = PROFILE.read_text().replace('joint = "l_talocrural"\naxis = "z"', 'joint = "l_talocrural"\naxis = "y"')
    text = text.replace('joint = "r_talocrural"\naxis = "z"', 'joint = "r_talocrural"\naxis = "y"')
    bare = parse_profile(text, PROFILE)
    assert roll_pairs(bare) == [] and len(roll_pairs(profile)) == 2
    notes = []
    assert stabilizer_for(_Group(bare, 0.1), bare, say=notes.append) is None
    assert len(notes) == 1 and "stabiliser off" in notes[0]
    with pytest.raises(RetargetError, match="nothing to stabilise"):
        Stabilizer(_Group(bare, 0.1), bare)


@pytest.mark.parametrize("switch", [None, "stabilizer = false"])
def test_drive_walk_says_whether_it_stabilised(tmp_path, capsys, switch):
    path = _with_walk_keys(tmp_path, *([switch] if switch else []))
    code = main(["drive", str(path), "--walk", "--speed", "0.1", "--sim", "--lockstep", "--duration", "1.5",
                 "--json"])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    s = json.loads(cap.out)
    assert s["stabilizer"] is (switch is None)
    if switch is None:
        assert s["stabilizer_reads"] == s["ticks"] and s["stabilizer_lost_reads"] == 0
