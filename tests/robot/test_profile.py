from pathlib import Path

import pytest

from robot import RobotError
from robot.profile import load_profile

PROFILES = Path(__file__).resolve().parents[2] / "profiles"


def test_shipped_profiles_load_with_their_actuators():
    hum = load_profile(PROFILES / "sim_humanoid.toml")
    assert hum.kind == "humanoid" and hum.safe_state == "torque_off" and len(hum.actuators) == 20
    assert [a.axis for a in hum.joint_actuators("l_hip")] == ["y", "z", "x"]
    assert hum.skeleton.height == pytest.approx(0.5)
    assert sorted(a.id for a in hum.actuators) == list(range(1, 21))
    arm = load_profile(PROFILES / "sim_puppet_arm.toml")
    assert arm.kind == "puppet" and arm.buses["arm"].protocol == "feetech-sts"


BASE = """[robot]
name = "t"

[buses.b]
port = "sim://dynamixel2"
protocol = "dynamixel2"

[actuators.knee]
bus = "b"
id = 1
joint = "l_knee"
axis = "x"
"""


@pytest.mark.parametrize("edit, line, words", [
    (lambda t: t.replace('joint = "l_knee"', 'joint = "l_kneee"'), 11, "unknown joint 'l_kneee'"),
    (lambda t: t.replace('axis = "x"', 'axis = "w"'), 12, "axis must be one of"),
    (lambda t: t.replace('bus = "b"', 'bus = "c"'), 9, "not in \\[buses\\]"),
    (lambda t: t + '\n[actuators.knee2]\nbus = "b"\nid = 1\njoint = "r_knee"\naxis = "x"\n', 16, "share id 1"),
    (lambda t: t.replace('name = "t"', 'name = "t'), 2, "not valid TOML"),
    (lambda t: t + "lower = 1.0\nupper = 0.5\n", 13, "lower limit 1.0 is above upper limit 0.5"),
    (lambda t: t.replace('[robot]\nname = "t"', '[robot]\nname = "t"\nsafe_state = "limp"'), 3, "safe_state"),
])
def test_bad_profiles_name_file_line_and_problem(tmp_path, edit, line, words):
    p = tmp_path / "robot.toml"
    p.write_text(edit(BASE))
    with pytest.raises(RobotError, match=words) as e:
        load_profile(p)
    assert e.value.file.endswith("robot.toml") and e.value.line == line, str(e.value)


def test_missing_profile():
    with pytest.raises(RobotError, match="no such profile file"):
        load_profile("/nonexistent/robot.toml")
