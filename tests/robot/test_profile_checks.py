"""Every profile field is checked when the profile loads, before a port is opened: a bad number, type or role is one
line naming the file and the line, and no simulated servo is ever switched on."""
import re
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robot import RobotError
from robot.profile import load_profile, parse_profile

PROFILES = Path(__file__).resolve().parents[2] / "profiles"
HUMANOID = (PROFILES / "sim_humanoid.toml").read_text()


def edit(text, table, key, value):
    """``text`` with ``key = value`` in ``[table]`` (replaced, or added after the header)."""
    head = re.search(r"^\[" + re.escape(table) + r"\]\n", text, re.MULTILINE)
    body_end = text.find("\n[", head.end())
    body_end = len(text) if body_end < 0 else body_end      # the last table runs to the end
    body = text[head.end():body_end]
    if re.search(rf"^{key} = .*$", body, re.MULTILINE):
        body = re.sub(rf"^{key} = .*$", lambda m: f"{key} = {value}", body, count=1, flags=re.MULTILINE)
    else:
        body = f"{key} = {value}\n" + body
    return text[:head.end()] + body + text[body_end:]


BAD = [("robot", "rate_hz", "0", "rate_hz = 0 is out of range"),
       ("robot", "rate_hz", "nan", "rate_hz must be a finite number"),
       ("robot", "rate_hz", "inf", "rate_hz must be a finite number"),
       ("robot", "rate_hz", "1e9", "rate_hz = 1000000000.0 is out of range"),
       ("robot", "rate_hz", '"fast"', "rate_hz must be a number"),
       ("robot", "kind", '"robot"', "kind must be one of humanoid, puppet"),
       ("body", "height", "1e308", "height = 1e+308 is out of range"),
       ("body", "mass", "-3", "mass = -3 is out of range"),
       ("body", "loa", "1.5", "loa must be a whole number"),
       ("body", "loa", "inf", "loa must be a finite number"),
       ("body", "foot_length", "0", "foot_length = 0 is out of range"),
       ("walk", "shaped_swing", '"yes"', "walk.shaped_swing must be true or false"),
       ("body", "foot_length", '"long"', "foot_length must be a number"),
       ("body", "foot_length", "0.9", "foot length must be positive and under the body's height"),
       ("actuators.l_knee", "id", "nan", "id must be a finite number"),
       ("actuators.l_knee", "lower", "nan", "lower must be a finite number"),
       ("actuators.l_knee", "upper", "-inf", "upper must be a finite number"),
       ("actuators.l_knee", "max_velocity", "inf", "max_velocity must be a finite number"),
       ("actuators.l_knee", "max_velocity", "-1", "max_velocity = -1 is out of range"),
       ("actuators.l_knee", "id", "300", "id = 300 is out of range"),
       ("actuators.l_knee", "id", "254", "id = 254 is out of range"),
       ("actuators.l_knee", "id", "2.5", "id must be a whole number"),
       ("actuators.l_knee", "model", '"xl430-w999"', "unknown servo model 'xl430-w999'"),
       # an XL-320 speaks Protocol 2.0 on its own control table: on an X-series bus it would be written at the X
       # series' addresses (Torque_Enable 64, Goal_Position 116), which are other registers or none on it
       ("actuators.l_knee", "model", '"xl-320"', "'xl-320' has the xl320 control table, but bus 'body' "
                                                 "(dynamixel2) drives x servos"),
       ("actuators.l_knee", "model", '"sts3215"', "put it on a feetech-sts bus"),
       ("buses.body", "baud", "-1", "baud = -1 is out of range"),
       ("safety", "hold_timeout", "nan", "safety.hold_timeout must be a finite number"),
       ("safety", "on_fault", '"ignore"', "on_fault must be one of stop, reenable"),
       ("safety", "bus_watchdog", "99", "bus_watchdog = 99 is out of range")]


@pytest.mark.parametrize("table, key, value, message", BAD, ids=[f"{t}.{k}={v}" for t, k, v, _ in BAD])
def test_a_bad_field_names_file_line_and_problem(tmp_path, table, key, value, message):
    text = HUMANOID if f"[{table}]" in HUMANOID else HUMANOID + f"\n[{table}]\n"
    bad = edit(text, table, key, value)
    p = tmp_path / "robot.toml"
    p.write_text(bad)
    line = next(i for i, s in enumerate(bad.splitlines(), 1) if s.startswith(f"{key} = {value}"))
    with pytest.raises(RobotError) as e:
        load_profile(p)
    assert message in str(e.value) and str(e.value).startswith(f"{p}:{line}: "), str(e.value)
    assert "\n" not in str(e.value)


def test_an_empty_profile_or_a_latin1_comment_is_refused_in_one_line(tmp_path):
    p = tmp_path / "empty.toml"
    p.write_text("")
    assert load_profile(p).actuators == []          # empty is a valid (if useless) profile, not a crash
    p.write_bytes(HUMANOID.encode() + b"\n# r\xe9glage du genou\n")
    with pytest.raises(RobotError, match=rf"{re.escape(str(p))}:\d+: not UTF-8 text"):
        load_profile(p)


toml_values = st.one_of(st.integers(-2**65, 2**65), st.floats(), st.text(max_size=6), st.booleans(),
                        st.lists(st.integers(), max_size=3))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(["robot", "body", "buses.body", "actuators.l_knee", "actuators.r_hip_yaw", "safety", "walk",
                        "walk.fast"]),
       st.sampled_from(["rate_hz", "kind", "safe_state", "loa", "height", "mass", "port", "protocol", "baud", "id",
                        "joint", "axis", "lower", "upper", "max_velocity", "bus", "input_timeout", "on_fault",
                        "smooth_goals", "shaped_swing", "stance_knee_flexion", "stabilizer_knee"]),
       toml_values)
def test_any_value_in_any_field_loads_or_gives_a_robot_error(table, key, value):
    import tomlkit
    text = HUMANOID if f"[{table}]" in HUMANOID else HUMANOID + f"\n[{table}]\n"
    try:
        rendered = tomlkit.item(value).as_string()
    except Exception:
        return
    try:
        prof = parse_profile(edit(text, table, key, rendered))
    except RobotError as e:
        assert "\n" not in str(e)
        return
    for a in prof.actuators:      # what loads is finite and ordered
        assert a.lower <= a.upper and 0 < a.max_velocity < 1e3 and 0 <= a.id <= 252
    assert 0 < prof.rate_hz <= 2000
