"""Robot and puppet profiles (TOML): the body, the buses, and which actuator drives which joint about which axis.

A profile is the one file a user edits for their robot::

    [robot]
    name = "sim-humanoid"
    kind = "humanoid"            # humanoid | puppet
    safe_state = "torque_off"    # what every exit path leaves the motors in: torque_off | hold
    rate_hz = 100

    [body]
    loa = 1                      # a built-in H-Anim humanoid ...
    height = 0.45                # ... scaled to this height (m); or: skeleton = "body.x3d" (relative path)
    mass = 2.0                   # kg

    [buses.main]
    port = "sim://dynamixel2"    # device path, pty path or simulated-bus URL
    protocol = "dynamixel2"      # dynamixel2 | dynamixel1 | feetech-sts | feetech-scs | mit-can | canopen
    baud = 1000000

    [actuators.l_knee]
    bus = "main"
    id = 4
    model = "xl430-w250"
    joint = "l_knee"             # H-Anim joint (1.x aliases accepted)
    axis = "x"                   # joint-local rotation axis this servo turns: x y z, or -x -y -z
    lower = 0.0                  # joint angle limits, rad
    upper = 2.2
    max_velocity = 3.0           # slew limit, rad/s

Several actuators on one joint make a spherical (or universal) joint whose rotation is the product of the
single-axis rotations in the order the actuators are listed (e.g. hip yaw, roll, pitch = y, z, x).
Sections this loader does not know (``[calibration]``, ``[walk]``, ...) are kept in :attr:`Profile.raw` for the
packages that own them; ``drivers.calibration`` reads and writes ``[calibration]``.
"""
from __future__ import annotations

import os
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import RigError, read_file
from .skeleton import Skeleton, humanoid

AXES = {"x": (0, 1.0), "y": (1, 1.0), "z": (2, 1.0), "-x": (0, -1.0), "-y": (1, -1.0), "-z": (2, -1.0)}
SAFE_STATES = ("torque_off", "hold")


@dataclass
class BusSpec:
    name: str
    port: str
    protocol: str
    baud: int = 1_000_000
    options: dict = field(default_factory=dict)


@dataclass
class Actuator:
    name: str
    bus: str
    id: int
    model: str
    joint: str
    axis: str
    lower: float
    upper: float
    max_velocity: float

    @property
    def axis_index(self) -> int:
        return AXES[self.axis][0]

    @property
    def axis_sign(self) -> float:
        return AXES[self.axis][1]


@dataclass
class Profile:
    path: Path | None
    name: str
    kind: str
    safe_state: str
    rate_hz: float
    skeleton: Skeleton
    mass: float
    buses: dict[str, BusSpec]
    actuators: list[Actuator]
    raw: dict

    def actuator(self, name: str) -> Actuator:
        for a in self.actuators:
            if a.name == name:
                return a
        raise RigError(f"profile {self.name!r} has no actuator {name!r}", self.path)

    def joint_actuators(self, joint: str) -> list[Actuator]:
        """Actuators of one joint in their listed (rotation) order."""
        j = self.skeleton.names[self.skeleton.index(joint)]
        return [a for a in self.actuators if a.joint == j]

    def section(self, name: str) -> dict:
        """A table this loader does not interpret (empty if absent)."""
        return self.raw.get(name, {})

    @property
    def limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(A,) lower and upper joint-angle limits of the actuators, rad."""
        return (np.array([a.lower for a in self.actuators]), np.array([a.upper for a in self.actuators]))


def _line_of(text: str, pattern: str) -> int | None:
    m = re.search(pattern, text, re.MULTILINE)
    return text.count("\n", 0, m.start()) + 1 if m else None


def load_profile(path: str | os.PathLike) -> Profile:
    """Read and check a profile; every problem is a :class:`RigError` naming the file and line."""
    path = Path(path)
    text = read_file(path, "profile file")
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        m = re.search(r"line (\d+)", str(e))
        raise RigError(f"not valid TOML: {str(e).split(' (at')[0]}", path, int(m.group(1)) if m else None) from None

    def fail(msg, table=None, key=None):
        line = None
        if table is not None:
            line = _line_of(text, r"^\s*\[\s*" + re.escape(table).replace(r"\.", r"\s*\.\s*") + r"\s*\]")
            if key is not None and line is not None:
                sub = _line_of("\n".join(text.splitlines()[line - 1:]), r"^\s*" + re.escape(key) + r"\s*=")
                line = line + sub - 1 if sub else line
        raise RigError(msg, path, line)

    robot = raw.get("robot", {})
    name = str(robot.get("name", path.stem))
    kind = robot.get("kind", "humanoid")
    if kind not in ("humanoid", "puppet"):
        fail(f"robot.kind must be humanoid or puppet, got {kind!r}", "robot", "kind")
    safe = robot.get("safe_state", "torque_off")
    if safe not in SAFE_STATES:
        fail(f"robot.safe_state must be one of {', '.join(SAFE_STATES)}, got {safe!r}", "robot", "safe_state")
    rate = float(robot.get("rate_hz", 100.0))

    body = raw.get("body", {})
    if "skeleton" in body:
        from .formats import read_skeleton  # a file format is a leaf module; import it only when asked

        skel = read_skeleton(path.parent / body["skeleton"])
        if "height" in body:
            skel = skel.scaled(float(body["height"]))
    else:
        try:
            skel = humanoid(int(body.get("loa", 1)), float(body["height"]) if "height" in body else None)
        except RigError as e:
            fail(e.message, "body")
    mass = float(body.get("mass", 0.0))

    buses = {}
    for bname, b in raw.get("buses", {}).items():
        for key in ("port", "protocol"):
            if key not in b:
                fail(f"bus {bname!r} needs {key!r}", f"buses.{bname}")
        extra = {k: v for k, v in b.items() if k not in ("port", "protocol", "baud")}
        buses[bname] = BusSpec(bname, str(b["port"]), str(b["protocol"]), int(b.get("baud", 1_000_000)), extra)

    actuators = []
    seen_ids = {}
    for aname, a in raw.get("actuators", {}).items():
        table = f"actuators.{aname}"
        for key in ("bus", "id", "joint", "axis"):
            if key not in a:
                fail(f"actuator {aname!r} needs {key!r}", table)
        if a["bus"] not in buses:
            fail(f"actuator {aname!r} is on bus {a['bus']!r}, which is not in [buses]", table, "bus")
        if a["joint"] not in skel:
            fail(f"actuator {aname!r} drives unknown joint {a['joint']!r}", table, "joint")
        if a["axis"] not in AXES:
            fail(f"actuator {aname!r}: axis must be one of {' '.join(AXES)}, got {a['axis']!r}", table, "axis")
        key = (a["bus"], int(a["id"]))
        if key in seen_ids:
            fail(f"actuators {seen_ids[key]!r} and {aname!r} share id {a['id']} on bus {a['bus']!r}", table, "id")
        seen_ids[key] = aname
        j = skel.index(a["joint"])
        ax = AXES[a["axis"]][0]
        lower = float(a.get("lower", skel.lower[j, ax]))
        upper = float(a.get("upper", skel.upper[j, ax]))
        if lower > upper:
            fail(f"actuator {aname!r}: lower limit {lower} is above upper limit {upper}", table, "lower")
        mv = float(a.get("max_velocity", 3.0))
        if not mv > 0:
            fail(f"actuator {aname!r}: max_velocity must be positive", table, "max_velocity")
        actuators.append(Actuator(aname, a["bus"], int(a["id"]), str(a.get("model", "")), skel.names[j], a["axis"],
                                  lower, upper, mv))
    return Profile(path, name, kind, safe, rate, skel, mass, buses, actuators, raw)
