"""The physics twin: servos whose shafts MuJoCo moves, driven through the real SDK bytes, settle where their
firmware's loop says; the shipped humanoid stands in it; a limp one falls and the twin says so. Simulated time."""
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

import drivers.sim as sim
from drivers import open_bus
from drivers.models import get_model
from drivers.sim import SimBus
from retarget.loop import SimulatedClock
from robot.hardware import Hardware
from robot.physics_twin import MujocoPlant, physics_twin, polygon_margin
from robot.profile import load_profile
from robot.twin import simulated_twin, twin_buses

PROFILES = Path(__file__).resolve().parents[2] / "profiles"
XL430 = get_model("xl430-w250")
TPR = 4096 / (2 * math.pi)
ARM = """<mujoco><option timestep="0.001" gravity="0 0 {g}"/><worldbody>
  <body name="arm"><joint name="hinge" type="hinge" axis="0 1 0" armature="0.02"/>
    <geom type="capsule" fromto="0 0 0 {length} 0 0" size="0.005" mass="0"/>
    <body pos="{length} 0 0"><inertial pos="0 0 0" mass="{mass}" diaginertia="1e-6 1e-6 1e-6"/></body>
  </body></worldbody><actuator><motor name="hinge" joint="hinge"/></actuator></mujoco>"""


def _arm(name, mass=0.5, length=0.1, g=-9.81, protocol="dynamixel2", model="xl430-w250"):
    """A horizontal arm of ``mass`` kg at ``length`` m on one servo (ID 1) in MuJoCo, and the SDK bus to it."""
    clock = SimulatedClock()
    url = f"sim://{protocol}?model={model}&ids=1&name={name}"
    sim.forget(url)
    simbus = sim.register(url, SimBus(protocol, model, "1", clock=clock))
    mj = mujoco.MjModel.from_xml_string(ARM.format(mass=mass, length=length, g=g))
    plant = MujocoPlant(mj, [simbus.servo(1)], ["hinge"], scale=[TPR], offset=[get_model(model).center],
                        clock=clock, hold_until_torque=False)
    return open_bus(url, protocol), clock, plant


def _wait(bus, clock, seconds):
    for _ in range(int(seconds * 100)):
        clock.sleep(0.01)
        bus.read(1, "Present_Position")      # every transaction steps the servo, and the servo the physics


def _expected_sag(load, p_gain):
    """Ticks past the goal where P-only firmware holds gravity's m g L cos(q): PWM = P/128 * e balances it."""
    e = 0.0
    for _ in range(50):
        q = e / TPR
        e = load * math.cos(q) * 885 / (XL430.stall_torque * p_gain / 128)
    return e


def test_a_loaded_servo_settles_where_its_p_gain_says():
    bus, clock, plant = _arm("arm-load")
    with bus:
        bus.write(1, "Torque_Enable", 1)
        bus.write(1, "Goal_Position", 2048)
        _wait(bus, clock, 3.0)
        load = 0.5 * 9.81 * 0.1                        # N·m of gravity on the horn at horizontal
        sag = _expected_sag(load, 640)
        assert sag > 40                                # a visible sag at the factory gain (about 58 ticks)
        assert bus.read(1, "Present_Position") == pytest.approx(2048 + sag, abs=1.0)
        # Present_Load (0.1 % of stall torque) carries what the motor pushes against gravity
        shown = bus.read(1, "Present_Current")
        assert shown == pytest.approx(-1000 * load * math.cos(sag / TPR) / XL430.stall_torque, abs=3)
        assert plant.data.qpos[0] * TPR == pytest.approx(bus.read(1, "Present_Position") - 2048, abs=0.6)
        bus.write(1, "Position_P_Gain", 1280)          # a stiffer loop over the bus: half the sag
        _wait(bus, clock, 2.0)
        assert bus.read(1, "Present_Position") == pytest.approx(2048 + _expected_sag(load, 1280), abs=1.0)


def test_a_loaded_feetech_servo_settles_where_its_p_coefficient_says():
    bus, clock, _ = _arm("arm-sts", protocol="feetech-sts", model="sts3215")
    sts = get_model("sts3215")
    with bus:
        bus.write(1, "Torque_Enable", 1)
        bus.write(1, "Goal_Position", 2048)
        _wait(bus, clock, 3.0)
        load = 0.5 * 9.81 * 0.1
        # Feetech's loop: PWM (1000 = 100 %) = P_Coefficient / 4 per tick of error (the scale is this toolkit's
        # reading: Feetech publishes none), so the default P = 32 holds gravity here
        sag = 0.0
        for _ in range(50):
            sag = load * math.cos(sag / TPR) * 1000 / (sts.stall_torque * 32 / 4)
        assert bus.read(1, "Present_Position") == pytest.approx(2048 + sag, abs=1.0)
        bus.write(1, "Torque_Enable", 0)          # limp: gravity swings it down (+q about +y tips +x down)
        lowest = 0
        for _ in range(100):
            clock.sleep(0.01)
            lowest = max(lowest, bus.read(1, "Present_Position") - 2048)
        assert lowest > 0.45 * 4096 / 2               # it swung through hanging straight down (a quarter turn)


def test_profile_velocity_and_the_torque_speed_line_are_honoured():
    bus, clock, _ = _arm("arm-profile", mass=0.05, g=0.0)
    with bus:
        bus.write(1, "Torque_Enable", 1)
        bus.write(1, "Profile_Velocity", 20)           # 20 x 0.229 rpm = 0.48 rad/s
        bus.write(1, "Goal_Position", 2048 + 1000)
        _wait(bus, clock, 1.0)
        mid = bus.read(1, "Present_Velocity")
        assert mid == pytest.approx(20, abs=2)
        bus.write(1, "Profile_Velocity", 0)            # no profile: the step is limited by the motor alone
        bus.write(1, "Goal_Position", 2048 - 2000)
        peak = 0
        for _ in range(60):
            clock.sleep(0.005)
            peak = max(peak, abs(bus.read(1, "Present_Velocity")))
        no_load = XL430.no_load_speed / (0.229 * 2 * math.pi / 60)    # in Present_Velocity units
        assert 0.7 * no_load < peak <= no_load


def test_feetech_goal_speed_and_dynamixel_velocity_mode_are_honoured():
    bus, clock, _ = _arm("arm-sts-speed", mass=0.05, g=0.0, protocol="feetech-sts", model="sts3215")
    with bus:
        bus.write(1, "Torque_Enable", 1)
        bus.write(1, "Goal_Velocity", 500)               # steps/s: the speed cap of a position move
        bus.write(1, "Goal_Position", 2048 + 1500)
        _wait(bus, clock, 1.0)
        assert bus.read(1, "Present_Velocity") == pytest.approx(500, abs=25)
    bus, clock, plant = _arm("arm-wheel", mass=0.05, g=0.0)
    with bus:
        bus.write(1, "Operating_Mode", 1)                # velocity control
        bus.write(1, "Torque_Enable", 1)
        bus.write(1, "Goal_Velocity", 100)               # 100 x 0.229 rpm = 2.4 rad/s
        _wait(bus, clock, 1.0)
        assert bus.read(1, "Present_Velocity") == pytest.approx(100, abs=10)
        assert plant.data.qvel[0] == pytest.approx(100 * 0.229 * 2 * math.pi / 60, rel=0.1)


def test_the_shipped_humanoid_stands_for_ten_seconds_and_reads_its_physics():
    profile = load_profile(PROFILES / "sim_humanoid.toml")
    clock = SimulatedClock()
    twin = simulated_twin(profile, clock=clock)
    plant, balance = physics_twin(profile, twin, clock=clock)
    stand = np.zeros(len(profile.actuators))          # the profile's rest pose: every actuator at 0 rad
    with Hardware(twin, clock=clock) as hw:
        hw.enable()
        for _ in range(1000):
            hw.write(stand)
            clock.sleep(0.01)
        present = hw.read()
        assert not balance.fell
        assert plant.t == pytest.approx(10.0, abs=0.02)
        summary = balance.summary()
        assert summary["min_cop_margin_m"] > 0.0       # the centre of pressure stayed on the feet
        assert summary["peak_contact_force_n"] == pytest.approx(summary["weight_n"], rel=0.2)
        trunk, tilt = balance.trunk()
        assert trunk[2] > 0.9 * balance.height0 and tilt < 0.3
        # what the SDK read is where MuJoCo has the joints (to a tick), and gravity bent the ankles
        assert present == pytest.approx(plant.data.qpos[plant.qadr], abs=2 / TPR)
        ankle = profile.actuators.index(profile.actuator("l_ankle_pitch"))
        assert abs(present[ankle]) >= 3 / TPR      # a few ticks off its goal (XM430s at P 1600: stiff ankles)


def test_a_humanoid_whose_knees_go_limp_falls_and_the_twin_says_so():
    profile = load_profile(PROFILES / "sim_humanoid.toml")
    clock = SimulatedClock()
    twin = simulated_twin(profile, clock=clock)
    plant, balance = physics_twin(profile, twin, clock=clock)
    bus = twin_buses(twin)["body"]
    with Hardware(twin, clock=clock) as hw:
        hw.enable()
        for _ in range(50):
            hw.write(np.zeros(len(profile.actuators)))
            clock.sleep(0.01)
        assert not balance.fell
        for name in ("l_knee", "r_knee", "l_hip_pitch", "r_hip_pitch"):
            bus.servo(profile.actuator(name).id).write(64, b"\x00")   # Torque_Enable off: a brown-out
        for _ in range(300):
            clock.sleep(0.01)
            hw.read()
        assert balance.fell and 0.0 < balance.summary()["fell_after_s"] < 3.5


def test_polygon_margin():
    square = np.array([[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1], [0.05, 0.05]])
    assert polygon_margin(np.array([0.05, 0.05]), square) == pytest.approx(0.05)
    assert polygon_margin(np.array([0.09, 0.05]), square) == pytest.approx(0.01)
    assert polygon_margin(np.array([0.12, 0.05]), square) == pytest.approx(-0.02)
    assert polygon_margin(np.array([0.05, 0.02]), square[:2]) == pytest.approx(-0.02)   # an edge has no inside


def test_the_firmware_loop_is_ready_before_torque_comes_on(monkeypatch):
    # its first call loads numba's cache (~0.3 s): done while the twin is built, not on the first physics step
    # after torque-on, where a wall-clock-paced twin would drop that much time with the robot on its own feet
    from drivers.sim import firmware

    calls = []
    real = firmware._loop
    monkeypatch.setattr(firmware, "_loop", lambda *a: calls.append(a) or real(*a))
    profile = load_profile(Path(__file__).resolve().parents[2] / "profiles" / "sim_humanoid.toml")
    clock = SimulatedClock()
    twin = simulated_twin(profile, clock=clock)
    plant, _ = physics_twin(profile, twin, clock=clock)
    assert len(calls) == 1 and not plant.live            # called once, while nothing holds torque
    assert isinstance(calls[0][2], float)                 # with the argument types every later call has
    assert all(isinstance(a, np.ndarray) and a.dtype == np.float64 and a.ndim == 1 and len(a) == 20
               for k, a in enumerate(calls[0]) if k != 2)


def test_a_robot_set_down_in_a_pose_is_ramped_in_from_that_pose():
    # physics_twin(start=) turns the shafts there by hand before any time has passed on the simulated clock: the
    # servos' Present_Position must show it at once, or the enable reads the centre tick, the supervisor ramps in
    # from the rest pose (straight legs) and the crouched robot is thrown up off its soles (it hopped 3.4 cm)
    profile = load_profile(PROFILES / "sim_humanoid.toml")
    crouch = np.zeros(len(profile.actuators))
    for side in "lr":
        crouch[profile.actuators.index(profile.actuator(f"{side}_hip_pitch"))] = -0.4
        crouch[profile.actuators.index(profile.actuator(f"{side}_knee"))] = 0.8
        crouch[profile.actuators.index(profile.actuator(f"{side}_ankle_pitch"))] = -0.4
    clock = SimulatedClock()
    twin = simulated_twin(profile, clock=clock)
    plant, balance = physics_twin(profile, twin, clock=clock, start=crouch)
    heights = []
    plant.observers.append(lambda p: heights.append(float(p.data.xpos[1][2])))
    with Hardware(twin, clock=clock) as hw:
        assert hw.read() == pytest.approx(crouch, abs=2 / TPR)     # before torque: where the hand put the joints
        hw.enable()
        for _ in range(100):
            clock.sleep(0.01)
            hw.write(crouch)
            assert hw.read() == pytest.approx(crouch, abs=0.05)   # never ramped away from the pose it stood in
    assert not balance.fell
    assert max(heights) - min(heights) < 0.002                     # set down, not thrown
