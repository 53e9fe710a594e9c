"""Calibration files: the profile's ``[calibration.<actuator>]`` tables and LeRobot's calibration JSON.

The tick math (zero, direction, range, the encoder seam) is :mod:`drivers.calibration`; this module only reads and
writes it. The profile's tables come from the profile's own parse (:func:`robot.profile.load_profile`), and are
written back with tomlkit so every other line and comment of the user's file survives.
"""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Mapping

import tomlkit

from drivers.calibration import CalibrationError, JointCalibration

from .errors import RobotError
from .profile import Profile, load_profile
from .tomlfile import read_text

FIELDS = ("zero", "direction", "range_min", "range_max", "homing_offset", "ticks_per_rev", "wraps_at")


def read_calibration(profile: Profile | str | os.PathLike) -> dict[str, JointCalibration]:
    """The ``[calibration.<actuator>]`` tables of a profile (empty if it has none)."""
    if not isinstance(profile, Profile):
        profile = load_profile(profile)
    section = profile.section("calibration")
    if not isinstance(section, Mapping):
        raise profile.error("calibration must be a table of [calibration.<actuator>] tables", "calibration")
    out = {}
    for name, table in section.items():
        where = f"calibration.{name}"
        if not isinstance(table, Mapping):
            raise profile.error(f"{where} must be a table", where)
        unknown = set(table) - set(FIELDS)
        if unknown:
            key = sorted(unknown)[0]
            raise profile.error(f"{where}: unknown key {key!r} (known: {', '.join(FIELDS)})", where, key)
        if "zero" not in table:
            raise profile.error(f"{where} needs 'zero'", where)
        kw = {}
        for key in FIELDS:
            if key in table:
                v = table[key]
                want = float if key == "ticks_per_rev" else int
                if isinstance(v, bool) or not isinstance(v, (int, float)) or v != v or v in (float("inf"), -float("inf")) \
                        or (want is int and v != int(v)):
                    raise profile.error(f"{where}.{key} must be {'a number' if want is float else 'an integer'}, "
                                        f"got {v!r}", where, key)
                kw[key] = want(v)
        try:
            out[name] = JointCalibration(**kw)
        except CalibrationError as e:
            raise profile.error(f"{where}: {e}", where) from None
    return out


def write_calibration(path: str | os.PathLike, cals: Mapping[str, JointCalibration]) -> None:
    """Set ``[calibration.<actuator>]`` for each entry of ``cals`` in the profile, keeping every other line and comment."""
    path = Path(path)
    doc = load_profile(path).doc
    if "calibration" not in doc:
        doc.add(tomlkit.nl())
        doc.add(tomlkit.comment("Written by `marionette calibrate`: servo readings in ticks, see robot/calibration.py."))
        doc.add("calibration", tomlkit.table(is_super_table=True))
    section = doc["calibration"]
    for name, c in cals.items():
        t = tomlkit.table()
        for key in FIELDS:
            v = getattr(c, key)
            t.add(key, float(v) if key == "ticks_per_rev" else int(v))
        section[name] = t
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(tomlkit.dumps(doc), encoding="utf-8")
    os.replace(tmp, path)  # a crash mid-write must not leave half a profile


# ---- LeRobot's calibration JSON ----------------------------------------------------------------------------------

def to_lerobot(cals: Mapping[str, JointCalibration], ids: Mapping[str, int]) -> dict:
    """LeRobot's ``{motor: {"id", "drive_mode", "homing_offset", "range_min", "range_max"}}`` (raw ticks).

    LeRobot has no zero field: it takes the middle of the range as 0 degrees, so a zero elsewhere does not survive
    a round trip through LeRobot (everything else does).
    """
    return {name: {"id": int(ids[name]), "drive_mode": 1 if c.direction < 0 else 0, "homing_offset": int(c.homing_offset),
                   "range_min": int(c.range_min), "range_max": int(c.range_max)} for name, c in cals.items()}


def from_lerobot(data: Mapping, source: str = "LeRobot calibration") -> tuple[dict[str, JointCalibration], dict[str, int]]:
    """Inverse of :func:`to_lerobot`: (calibrations with zero at mid-range, ids)."""
    cals, ids = {}, {}
    if not isinstance(data, Mapping):
        raise RobotError(f"{source}: expected an object of motors, got {type(data).__name__}")
    for name, m in data.items():
        if not isinstance(m, Mapping):
            raise RobotError(f"{source}: motor {name!r} must be an object, got {type(m).__name__}")
        try:
            lo, hi = int(m["range_min"]), int(m["range_max"])
            ids[name] = int(m["id"])
            n = 4096
            wraps = n if 0 <= lo < n and 0 <= hi < n else 0
            mid = (lo + ((hi - lo) % n) // 2) % n if wraps else (lo + hi) // 2
            cals[name] = JointCalibration(zero=int(mid), direction=-1 if int(m.get("drive_mode", 0)) else 1,
                                          range_min=lo, range_max=hi, homing_offset=int(m.get("homing_offset", 0)),
                                          wraps_at=wraps)
        except KeyError as e:
            raise RobotError(f"{source}: motor {name!r} lacks {e.args[0]!r}") from None
        except (TypeError, ValueError, OverflowError, CalibrationError) as e:
            raise RobotError(f"{source}: motor {name!r}: {e}") from None
    return cals, ids


def read_lerobot_json(path: str | os.PathLike) -> tuple[dict[str, JointCalibration], dict[str, int]]:
    path = Path(path)
    text = read_text(path, "LeRobot calibration file")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise RobotError(f"not valid JSON: {e.msg}", path, e.lineno) from None
    except RecursionError:
        raise RobotError("JSON nested too deeply to be a calibration file", path) from None
    return from_lerobot(data, str(path))


def write_lerobot_json(path: str | os.PathLike, cals: Mapping[str, JointCalibration], ids: Mapping[str, int]) -> None:
    Path(path).write_text(json.dumps(to_lerobot(cals, ids), indent=4) + "\n", encoding="utf-8")
