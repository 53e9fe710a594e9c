"""One profile, two kinds of bus: serial Dynamixel arms and MIT-mode CAN legs, driven by the loop through the
supervisor, every actuator left torque-off on the way out."""
import numpy as np

import drivers.sim as sim
from retarget.drive import AnglesSource, drive
from robot.hardware import Hardware
from robot.profile import parse_profile

MIXED = """
[robot]
name = "mixed"
rate_hz = 100

[body]
loa = 1
height = 1.0

[buses.arms]
port = "sim://dynamixel2?model=xl430-w250&ids=1-2&name=mixed-arms"
protocol = "dynamixel2"

[buses.legs]
protocol = "mit-can"
interface = "virtual"
channel = "mixed-legs"
vendor = "damiao-dm4310"
simulate = true
kp = 20.0
kd = 1.0

[actuators.l_shoulder_pitch]
bus = "arms"
id = 1
model = "xl430-w250"
joint = "l_shoulder"
axis = "x"
lower = -1.0
upper = 1.0

[actuators.l_elbow]
bus = "arms"
id = 2
model = "xl430-w250"
joint = "l_elbow"
axis = "x"
lower = -2.0
upper = 0.0

[actuators.l_knee]
bus = "legs"
id = 1
model = "damiao-dm4310"
joint = "l_knee"
axis = "x"
lower = 0.0
upper = 1.5

[actuators.r_knee]
bus = "legs"
id = 2
model = "damiao-dm4310"
joint = "r_knee"
axis = "x"
lower = 0.0
upper = 1.5
"""


def test_a_serial_and_a_can_bus_in_one_profile_are_driven_and_left_safe():
    sim.forget()
    profile = parse_profile(MIXED)
    t = np.arange(100) / 100.0
    angles = np.stack([0.3 * np.sin(2 * np.pi * t), -0.5 - 0.3 * np.sin(2 * np.pi * t),
                       0.4 + 0.2 * np.sin(2 * np.pi * t), 0.4 - 0.2 * np.sin(2 * np.pi * t)], axis=1)
    with Hardware(profile) as hw:
        kinds = sorted(type(g).__name__ for g, _ in hw.groups)
        assert kinds == ["MitGroup", "SerialGroup"]
        run = drive(hw, AnglesSource(angles, 100.0), rate_hz=100.0, duration=1.0, policy=profile.safety)
        can = next(g for g, _ in hw.groups if type(g).__name__ == "MitGroup")
        motors = can.sim.motors
    assert run.supervisor["safe_state_ok"] and run.supervisor["unconfirmed"] == []
    assert np.nanmax(run.tracking_error()) < 0.2
    serial = sim.bus_for_url("sim://dynamixel2?model=xl430-w250&ids=1-2&name=mixed-arms")
    assert not any(serial.servo(i).torque for i in (1, 2))
    assert not any(m.enabled for m in motors.values())
    sim.forget()
