import numpy as np
import pytest

from drivers.can.sim import SimMitBus
from robot import LimitError, RobotError
from robot.mit_group import MitGroup

from .conftest import ActuatorSpec, BusSpec

MODEL = "damiao-dm4310"
NAMES = ["l_hip_pitch", "l_knee", "l_ankle_pitch"]


def actuators():
    return [ActuatorSpec(n, i + 1, MODEL, -1.0, 1.5, 2.0) for i, n in enumerate(NAMES)]


@pytest.fixture
def sim(channel, clock):
    with SimMitBus("virtual", channel, MODEL, [1, 2, 3], clock=clock) as s:
        yield s


def group(channel, clock, safe_state="torque_off", **opts):
    spec = BusSpec("legs", "mit-can", {"interface": "virtual", "channel": channel, "kp": 40.0, "kd": 1.5,
                                       "timeout": 0.5, **opts})
    return MitGroup(spec, actuators(), safe_state=safe_state, clock=clock)


def drive(g, clock, goal, seconds=1.5, dt=0.01):
    start = g.read()
    for k in range(1, int(seconds / dt) + 1):
        clock.advance(dt)
        g.write(start + (np.asarray(goal) - start) * min(1.0, k * dt / (seconds * 0.6)))


def positions(sim):
    sim.step()
    return np.array([m.position for m in sim.motors.values()])


def assert_limp(sim, clock):
    assert not any(m.enabled for m in sim.motors.values())
    before = positions(sim)
    clock.advance(1.0)
    assert positions(sim) == pytest.approx(before, abs=1e-9)      # torque off, nothing drives the joints


def test_drive_to_a_goal_then_torque_off_after_the_block(sim, channel, clock):
    goal = np.array([0.4, 1.0, -0.3])
    with group(channel, clock) as g:
        rows = g.check()
        assert [r["name"] for r in rows] == NAMES and rows[0]["model"] == MODEL
        g.enable()
        drive(g, clock, goal)
        for _ in range(50):               # hold the goal while the joints settle
            clock.advance(0.01)
            g.write(goal)
        state = g.read_state()
        assert state.position == pytest.approx(goal, abs=0.01)
        assert np.all(np.isfinite(state.effort)) and np.all(state.temperature >= 20)
        assert g.faults() == {}
    assert_limp(sim, clock)
    assert positions(sim) == pytest.approx(goal, abs=0.02)


def test_safe_state_after_an_exception(sim, channel, clock):
    with pytest.raises(ZeroDivisionError):
        with group(channel, clock) as g:
            g.enable()
            drive(g, clock, [0.3, 0.3, 0.3], seconds=0.5)
            1 / 0
    assert_limp(sim, clock)


def test_goal_outside_limits_is_refused_and_nothing_is_sent(sim, channel, clock):
    with group(channel, clock) as g:
        g.enable()
        sent, frames = g.bus.stats["sent"], sim.stats["frames"]
        with pytest.raises(LimitError, match="l_knee: goal 2.0000 rad is outside its limits"):
            g.write([0.0, 2.0, 0.0])
        clock.advance(0.001)
        with pytest.raises(LimitError, match="slew limit"):
            g.write([0.5, 0.0, 0.0])
        assert g.bus.stats["sent"] == sent and sim.stats["frames"] == frames
        assert [m.cmd.p for m in sim.motors.values()] == pytest.approx([0.0, 0.0, 0.0], abs=1e-3)


def test_hold_safe_state_keeps_the_pose_with_the_profile_gains(sim, channel, clock):
    with group(channel, clock, safe_state="hold") as g:
        g.enable()
        drive(g, clock, [0.5, 0.5, 0.5])
    assert all(m.enabled for m in sim.motors.values())
    assert all(m.cmd.kp == pytest.approx(40.0, abs=0.2) for m in sim.motors.values())
    held = positions(sim)
    sim.motors[1].external_torque = 2.0           # a push: the motor resists with kp
    clock.advance(1.0)
    assert positions(sim) == pytest.approx(held, abs=0.06)
    assert all(m.cmd.p == pytest.approx(h, abs=1e-3) for m, h in zip(sim.motors.values(), held))


def test_write_before_enable_and_silent_motors_are_errors(sim, channel, clock):
    with group(channel, clock, timeout=0.05) as g:
        with pytest.raises(RobotError, match="enable"):
            g.write([0.0, 0.0, 0.0])
        sim.silence(2)
        with pytest.raises(RobotError, match="no reply from l_knee"):
            g.check()
        with pytest.raises(RobotError, match="cannot enable.*l_knee: no reply"):
            g.enable()
        assert not any(m.enabled for m in sim.motors.values())
        sim.silence(2, False)
        g.enable()
        sim.silence(3)
        with pytest.raises(RobotError, match="l_ankle_pitch stopped answering"):
            for _ in range(5):
                clock.advance(0.01)
                g.write(g.limits.last_goal)
        sim.silence(3, False)


def test_a_motor_fault_stops_the_group_naming_the_joint(sim, channel, clock):
    with group(channel, clock) as g:
        g.enable()
        sim.motors[1].trip("over_temp")
        clock.advance(0.01)
        with pytest.raises(RobotError, match="l_hip_pitch reports over-temp"):
            g.write(g.limits.last_goal)
        assert g.faults() == {"l_hip_pitch": "over-temp"}


def test_missing_gains_and_unknown_models_are_one_line_errors(channel, clock):
    spec = BusSpec("legs", "mit-can", {"interface": "virtual", "channel": channel})
    with pytest.raises(RobotError, match="l_hip_pitch: no kp"):
        MitGroup(spec, actuators(), clock=clock)
    bad = [ActuatorSpec("x", 1, "damiao-dm9999", -1, 1, 1, {"kp": 1, "kd": 0})]
    with pytest.raises(RobotError, match="unknown CAN motor 'damiao-dm9999'"):
        MitGroup(spec, bad, clock=clock)


def test_simulate_option_starts_the_twin_in_process(channel):
    spec = BusSpec("legs", "mit-can", {"interface": "virtual", "channel": channel, "kp": 10.0, "kd": 0.5,
                                       "simulate": True, "timeout": 0.5})
    with MitGroup(spec, actuators()) as g:
        assert [r["id"] for r in g.check()] == [1, 2, 3]
        g.enable()
        assert g.torque_on and all(m.enabled for m in g.sim.motors.values())
        sim = g.sim
    assert not any(m.enabled for m in sim.motors.values())


def test_can_group_picks_the_group_by_protocol(sim, channel, clock):
    from robot.can_group import can_group

    spec = BusSpec("legs", "mit-can", {"interface": "virtual", "channel": channel, "kp": 1.0, "kd": 0.1})
    with can_group(spec, actuators(), clock=clock) as g:
        assert isinstance(g, MitGroup)
    with pytest.raises(RobotError, match="'dynamixel2' is not a CAN protocol"):
        can_group(BusSpec("body", "dynamixel2"), actuators())
    with pytest.raises(RobotError, match="bus 'legs': CAN interface 'socketcan'"):
        MitGroup(BusSpec("legs", "mit-can", {"interface": "socketcan", "channel": "can7", "kp": 1, "kd": 0}),
                 actuators())
