"""Smoothed goals (``[robot] smooth_goals``): each goal goes with the speed that reaches it in one loop period, in the
same sync write, so the servo moves through the period instead of stepping at its start (robot.goal_speed)."""
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

import drivers.sim as sim
import robot.physics_twin as twin_module
from drivers import open_bus
from drivers.models import get_model
from drivers.sim import SimBus
from retarget.loop import SimulatedClock
from robot import RobotError
from robot.goal_speed import HEADROOM
from robot.hardware import Hardware
from robot.physics_twin import MujocoPlant
from robot.profile import load_profile, parse_profile
from robot.serial_group import Joint, SerialGroup

PROFILES = Path(__file__).resolve().parents[2] / "profiles"
TPR = 4096 / (2 * math.pi)
XL430_SPEED = get_model("xl430-w250").units["velocity"]      # rad/s per Profile_Velocity count (0.229 rpm)


class Clock:
    def __init__(self):
        self.t = 10.0

    def __call__(self):
        return self.t


def _bus(name, protocol="dynamixel2", model="xl430-w250", ids="1-2"):
    clock = Clock()
    url = f"sim://{protocol}?model={model}&ids={ids}&name={name}"
    sim.forget(url)
    return url, sim.register(url, SimBus(protocol, model, ids, clock=clock)), clock


def _joints(model="xl430-w250"):
    return [Joint("hip", 1, -1.0, 1.0, 3.0, model=model), Joint("knee", 2, -1.0, 1.0, 3.0, model=model)]


def test_a_smoothed_goal_carries_the_speed_that_reaches_it_in_one_period():
    url, simbus, clock = _bus("goal-speed-x")
    with SerialGroup(open_bus(url, "dynamixel2"), _joints(), clock=clock, goal_period=0.01) as g:
        g.enable()
        assert [simbus.servo(i).get("Profile_Velocity") for i in (1, 2)] == [math.floor(3.0 / XL430_SPEED)] * 2
        clock.t += 0.01
        g.write([0.02, 0.0])                       # 2 rad/s for the hip, the knee stays
        hip, knee = simbus.servo(1), simbus.servo(2)
        assert hip.get("Goal_Position") == round(2048 + 0.02 * TPR)
        assert hip.get("Profile_Velocity") == math.ceil(2.0 * HEADROOM / XL430_SPEED)
        assert knee.get("Profile_Velocity") == 1   # never 0: to the servo that means "no limit"


def test_without_smoothing_the_goal_goes_alone_and_the_slew_cap_stays():
    url, simbus, clock = _bus("goal-speed-off")
    with SerialGroup(open_bus(url, "dynamixel2"), _joints(), clock=clock) as g:
        g.enable()
        clock.t += 0.01
        g.write([0.02, 0.0])
        assert simbus.servo(1).get("Goal_Position") == round(2048 + 0.02 * TPR)
        assert simbus.servo(1).get("Profile_Velocity") == math.floor(3.0 / XL430_SPEED)


def test_the_speed_sent_never_passes_the_slew_limit():
    url, simbus, clock = _bus("goal-speed-cap")
    with SerialGroup(open_bus(url, "dynamixel2"), _joints(), clock=clock, goal_period=0.01) as g:
        g.enable()
        clock.t += 0.01
        g.write([0.5, -0.5], clamp=True)           # clamped to 3 rad/s x 10 ms
        cap = math.floor(3.0 / XL430_SPEED)
        assert [simbus.servo(i).get("Profile_Velocity") for i in (1, 2)] == [cap, cap]
        assert simbus.servo(2).get("Goal_Position") == round(2048 - 0.03 * TPR)


def test_a_feetech_goal_goes_with_its_speed_and_no_goal_time():
    url, simbus, clock = _bus("goal-speed-sts", "feetech-sts", "sts3215")
    unit = get_model("sts3215").units["velocity"]
    with SerialGroup(open_bus(url, "feetech-sts"), _joints("sts3215"), clock=clock, goal_period=0.01) as g:
        g.enable()
        clock.t += 0.01
        g.write([-0.02, 0.01])
        s1, s2 = simbus.servo(1), simbus.servo(2)
        assert s1.get("Goal_Position") == round(2048 - 0.02 * TPR)
        assert s1.get("Goal_Velocity") == math.ceil(2.0 * HEADROOM / unit)      # a speed, whatever the direction
        assert s2.get("Goal_Velocity") == math.ceil(1.0 * HEADROOM / unit)
        assert s1.get("Goal_Time") == 0 and s2.get("Goal_Time") == 0


@pytest.mark.parametrize("protocol, model", [("dynamixel1", "ax-12a")])
def test_an_ax_goal_goes_with_its_moving_speed(protocol, model):
    url, simbus, clock = _bus(f"goal-speed-{model}", protocol, model)
    m = get_model(model)
    tpr = 1 / m.units["position"]                # ticks per rad (300 deg over 1024 ticks)
    with SerialGroup(open_bus(url, protocol), _joints(model), clock=clock, goal_period=0.01) as g:
        g.enable()
        clock.t += 0.01
        g.write([0.02, 0.0])
        s1 = simbus.servo(1)
        assert s1.get("Goal_Position") == round(m.center + 0.02 * tpr)
        assert s1.get("Moving_Speed") == math.ceil(2.0 * HEADROOM / m.units["velocity"])


def _ripple(smooth: bool) -> float:
    """The typical (median) swing of a servo's motor torque inside one 10 ms period while it follows a 1 rad/s ramp
    of goals sent at 100 Hz, through the SDK, with the shipped humanoid's gains (P 1600, D 4000), in MuJoCo."""
    clock = SimulatedClock()
    url = f"sim://dynamixel2?model=xm430-w350&ids=1&name=ripple-{smooth}"
    sim.forget(url)
    simbus = sim.register(url, SimBus("dynamixel2", "xm430-w350", "1", clock=clock))
    arm = mujoco.MjModel.from_xml_string(
        '<mujoco><option timestep="0.001" gravity="0 0 0"/><worldbody><body name="arm">'
        '<joint name="hinge" type="hinge" axis="0 1 0" armature="0.02"/>'
        '<inertial pos="0.1 0 0" mass="0.3" diaginertia="1e-4 1e-4 1e-4"/></body></worldbody>'
        '<actuator><motor name="hinge" joint="hinge"/></actuator></mujoco>')
    plant = MujocoPlant(arm, [simbus.servo(1)], ["hinge"], scale=[TPR], offset=[2048], clock=clock,
                        hold_until_torque=False)
    torques = []
    plant.observers.append(lambda p: torques.append((p.steps, float(p.firmware.torque[0]))))
    joint = Joint("hip", 1, -2.0, 2.0, 3.6, model="xm430-w350",
                  gains={"position_p_gain": 1600, "position_d_gain": 4000})
    with SerialGroup(open_bus(url, "dynamixel2"), [joint], clock=clock,
                     goal_period=0.01 if smooth else None) as g:
        g.enable()
        for k in range(1, 81):
            clock.sleep(0.01)
            g.write([0.01 * k])
    steps, tau = np.array(torques).T
    tau = tau[steps > 300]                       # the ramp under way (the first 0.3 s left out)
    n = len(tau) // 10 * 10
    per_tick = tau[:n].reshape(-1, 10)
    return float(np.median(per_tick.max(axis=1) - per_tick.min(axis=1)))


def test_smoothed_goals_take_the_tick_by_tick_kick_out_of_the_motor_torque(monkeypatch):
    monkeypatch.setattr(twin_module, "OBSERVE_EVERY", 1)
    stepped, smoothed = _ripple(False), _ripple(True)
    assert stepped > 1.0                         # N·m: every tick the D term kicks, then brakes (2.8 measured)
    assert smoothed < 0.1 * stepped              # 0.04 measured


def test_a_profile_that_smooths_its_goals_gets_them_at_its_loop_rate_and_a_bad_value_names_its_line(tmp_path):
    from robot.twin import simulated_twin

    shipped = load_profile(PROFILES / "sim_humanoid.toml")
    assert not shipped.smooth_goals             # off there until the wall-clock twin agrees (see its comment)
    with Hardware(simulated_twin(shipped)) as hw:
        assert all(g.goal_speed is None for g, _ in hw.groups)
    text = (PROFILES / "sim_humanoid.toml").read_text()
    path = tmp_path / "smooth.toml"
    path.write_text(text.replace("smooth_goals = false", "smooth_goals = true"))
    robot = load_profile(path)
    assert robot.smooth_goals
    with Hardware(simulated_twin(robot), rate_hz=50) as hw:
        groups = [g for g, _ in hw.groups]
        assert all(g.goal_speed is not None and g.goal_speed.period == pytest.approx(0.02) for g in groups)
    with pytest.raises(RobotError, match=r"sim_humanoid.toml:\d+: robot.smooth_goals must be true or false"):
        parse_profile(text.replace("smooth_goals = false", 'smooth_goals = "yes"'), PROFILES / "sim_humanoid.toml")
