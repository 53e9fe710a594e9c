"""LeRobot calibration JSON into a profile: matched by ID, names checked against IDs, the seam moved out of a travel
that crosses it, and every malformed file refused with one line before anything is written."""
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drivers.calibration import CalibrationTable
from robot import RobotError
from robot.calibrate import import_lerobot
from robot.calibration import from_lerobot, read_calibration
from robot.profile import load_profile

PROFILES = Path(__file__).resolve().parents[2] / "profiles"
ARM = {"shoulder_pitch": 1, "shoulder_roll": 2, "shoulder_yaw": 3, "elbow": 4, "wrist_pitch": 5, "wrist_roll": 6}


@pytest.fixture
def arm(tmp_path):
    p = tmp_path / "arm.toml"
    shutil.copy(PROFILES / "sim_puppet_arm.toml", p)
    return p


def motor(i, lo=1000, hi=3000, drive=0, offset=0):
    return {"id": i, "drive_mode": drive, "homing_offset": offset, "range_min": lo, "range_max": hi}


def test_motors_are_matched_by_id_when_the_names_differ(arm, tmp_path):
    # an SO-101 file: its names are not the profile's; ID 5 is the profile's wrist_pitch, ID 6 its wrist_roll
    data = {"shoulder_pan": motor(1), "shoulder_lift": motor(2), "elbow_flex": motor(3), "wrist_flex": motor(4),
            "wrist_roll": motor(5, 1100, 2900), "gripper": motor(6, 1900, 2900)}
    j = tmp_path / "so101.json"
    j.write_text(json.dumps(data))
    with pytest.raises(RobotError, match=r"motor 'wrist_roll' has ID 5, but the profile's 'wrist_roll' is ID 6"):
        import_lerobot(load_profile(arm), j)
    assert read_calibration(arm) == {}        # nothing written
    data["wrist_rotate"] = data.pop("wrist_roll")
    j.write_text(json.dumps(data))
    n, notes = import_lerobot(load_profile(arm), j)
    cals = read_calibration(arm)
    assert n == 6 and set(cals) == set(ARM)
    assert cals["wrist_pitch"].range_min == 1100 and cals["wrist_roll"].range_min == 1900   # by ID, not by name
    assert any("gripper (ID 6) -> wrist_roll" in s for s in notes)


def test_a_range_across_the_seam_moves_the_seam_out_of_the_travel(arm, tmp_path):
    j = tmp_path / "seam.json"
    j.write_text(json.dumps({"elbow": motor(4, 3500, 1500)}))
    n, notes = import_lerobot(load_profile(arm), j)
    c = read_calibration(arm)["elbow"]
    assert not c.crosses_seam and c.homing_offset != 0 and any("seam" in s for s in notes)
    # the travel is the same arc of the joint, now without a wrap: 2092 ticks, with its middle at mid-turn
    assert c.span == (1500 - 3500) % 4096 and abs((c.range_min + c.range_max) / 2 - 2048) <= 1
    lo, hi = CalibrationTable([c]).limits()
    assert hi[0] - lo[0] == pytest.approx(c.span * 2 * np.pi / 4096)


@pytest.mark.parametrize("data, message", [
    ({}, "has no motors"),
    ([], "expected an object of motors"),
    ({"a": motor(1), "b": motor(1)}, "motors 'a' and 'b' both have ID 1"),
    ({"a": motor(300)}, "id 300 is outside 0..252"),
    ({"a": motor(1, drive=5000)}, "drive_mode must be 0 or 1"),
    ({"a": dict(motor(1), range_min=1e400)}, "range_min must be a whole number"),
    ({"a": dict(motor(1), range_max="high")}, "range_max must be a whole number"),
    ({"a": motor(1, 0, 9000)}, "outside the encoder's 0..4095"),
    ({"a": {"id": 1, "range_min": 3}}, "lacks 'range_max'"),
    ({"a": 3}, "must be an object"),
])
def test_bad_lerobot_files_are_refused_with_one_line(data, message):
    with pytest.raises(RobotError, match=message):
        from_lerobot(data, "cal.json")


def test_unreadable_lerobot_files_name_the_file(arm, tmp_path):
    j = tmp_path / "bad.json"
    j.write_bytes(b'{"elbow": {"id": 4, "range_min": 1, "range_max": 2, "note": "\xe9"}}')
    with pytest.raises(RobotError, match=r"bad.json:1: not UTF-8"):
        import_lerobot(load_profile(arm), j)
    j.write_text("[" * 100_000)
    with pytest.raises(RobotError, match=r"bad.json"):
        import_lerobot(load_profile(arm), j)
    j.write_text(json.dumps({"x": motor(40)}))
    with pytest.raises(RobotError, match=r"motor 'x' \(ID 40\) matches no actuator"):
        import_lerobot(load_profile(arm), j)
    assert read_calibration(arm) == {}


json_values = st.recursive(st.none() | st.booleans() | st.integers(-2**70, 2**70) | st.floats() | st.text(max_size=5),
                           lambda c: st.lists(c, max_size=4) | st.dictionaries(st.text(max_size=5), c, max_size=4),
                           max_leaves=20)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(st.text(max_size=8), json_values | st.fixed_dictionaries(
    {k: st.integers(-5000, 5000) | st.floats() for k in ("id", "drive_mode", "homing_offset", "range_min",
                                                         "range_max")}), max_size=6))
def test_any_json_gives_calibrations_or_a_robot_error(data):
    try:
        cals, ids = from_lerobot(data, "fuzz.json")
    except RobotError:
        return
    assert set(cals) == set(ids) == set(data) and len(set(ids.values())) == len(ids)
    assert all(0 <= i <= 252 for i in ids.values())
