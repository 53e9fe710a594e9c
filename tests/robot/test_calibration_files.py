"""Calibration files: the profile's [calibration] tables (comments kept) and LeRobot's JSON, both ways."""
import json
import shutil
from pathlib import Path

import pytest

from drivers.calibration import JointCalibration
from robot import RobotError
from robot.calibration import (from_lerobot, read_calibration, read_lerobot_json, to_lerobot, write_calibration,
                               write_lerobot_json)

PROFILES = Path(__file__).resolve().parents[2] / "profiles"


def test_profile_tables_round_trip_and_keep_comments(tmp_path):
    p = tmp_path / "arm.toml"
    shutil.copy(PROFILES / "sim_puppet_arm.toml", p)
    before = p.read_text()
    cals = {"elbow": JointCalibration(zero=1900, direction=-1, range_min=1000, range_max=3000, homing_offset=-12),
            "wrist_roll": JointCalibration(zero=4000, range_min=3900, range_max=300)}
    write_calibration(p, cals)
    after = p.read_text()
    assert after.startswith(before.rstrip())  # every comment and table of the original is still there
    assert read_calibration(p) == cals
    write_calibration(p, {"elbow": JointCalibration(zero=2000)})
    got = read_calibration(p)
    assert got["elbow"] == JointCalibration(zero=2000) and got["wrist_roll"] == cals["wrist_roll"]
    from robot.profile import load_profile  # the profile loader still accepts the file
    assert "elbow" in load_profile(p).section("calibration")


def test_bad_calibration_table_names_file_and_line(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[robot]\nname = 'x'\n\n[calibration.elbow]\nzero = 100\ndirection = 2\n")
    with pytest.raises(RobotError, match=r"bad.toml:4: calibration.elbow: direction must be 1 or -1"):
        read_calibration(p)
    p.write_text("[calibration.elbow]\nzero = 100\nrange_min = 'low'\n")
    with pytest.raises(RobotError, match=r"bad.toml:3: calibration.elbow.range_min must be an integer"):
        read_calibration(p)
    p.write_text("[calibration.elbow]\nzero = 5000\n")
    with pytest.raises(RobotError, match=r"bad.toml:1: .*zero = 5000 is outside 0..4095"):
        read_calibration(p)


def test_lerobot_json_round_trip(tmp_path):
    cals = {"shoulder_pan": JointCalibration(zero=2000, direction=1, range_min=1000, range_max=3000, homing_offset=37),
            "gripper": JointCalibration(zero=2400, direction=-1, range_min=1900, range_max=2900, homing_offset=-5)}
    ids = {"shoulder_pan": 1, "gripper": 6}
    j = tmp_path / "so101.json"
    write_lerobot_json(j, cals, ids)
    data = json.loads(j.read_text())
    assert data["gripper"] == {"id": 6, "drive_mode": 1, "homing_offset": -5, "range_min": 1900, "range_max": 2900}
    back, back_ids = read_lerobot_json(j)
    assert back_ids == ids
    assert back["shoulder_pan"] == cals["shoulder_pan"]  # zero at mid-range survives
    assert back["gripper"].direction == -1 and back["gripper"].zero == 2400 and back["gripper"].homing_offset == -5


def test_lerobot_json_missing_field_is_named(tmp_path):
    with pytest.raises(RobotError, match="motor 'elbow' lacks 'range_max'"):
        from_lerobot({"elbow": {"id": 3, "range_min": 10}})
    j = tmp_path / "broken.json"
    j.write_text('{"a": \n')
    with pytest.raises(RobotError, match=r"broken.json:\d+: not valid JSON"):
        read_lerobot_json(j)
    assert to_lerobot({}, {}) == {}
