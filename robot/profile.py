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
    foot_length = 0.12           # optional: m heel to toe tip, each foot stretched about its ankle (rig.feet)

    [buses.main]
    port = "sim://dynamixel2"    # device path, pty path or simulated-bus URL
    protocol = "dynamixel2"      # dynamixel2 | dynamixel1 | feetech-sts | feetech-scs | mit-can | canopen
    baud = 1000000
    supply_v = 12.0              # optional: the volts its power supply gives every servo on it (the sim twin's too)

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
packages that own them; :mod:`robot.calibration` reads and writes ``[calibration]`` through the same parse
(tomlkit, so a write-back keeps every comment). Every number is checked here, before anything is opened or sent:
finite, in range, of the right type.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import tomlkit
from tomlkit.exceptions import ParseError

from rig import RigError, Skeleton, humanoid

from drivers.protocols import PROTOCOLS

from .actuator import SAFE_STATES
from .errors import RobotError
from .safety import SafetyPolicy, safety_policy
from .tomlfile import line_of, read_text

#: protocols of CAN actuator groups (robot.can_group.GROUPS; a test keeps the two in step); their buses name a
#: python-can ``interface`` and ``channel`` instead of a ``port``
CAN_PROTOCOLS = ("mit-can", "canopen")
AXES = {"x": (0, 1.0), "y": (1, 1.0), "z": (2, 1.0), "-x": (0, -1.0), "-y": (1, -1.0), "-z": (2, -1.0)}
KINDS = ("humanoid", "puppet")
MAX_RATE_HZ = 2000.0        # no serial or CAN bus here closes a read + write cycle faster
MAX_VELOCITY = 100.0        # rad/s; faster than any servo or quasi-direct drive this toolkit drives
_BUS_KEYS = ("port", "protocol", "baud", "supply_v", "position_p_gain", "position_d_gain", "position_i_gain")
#: position-loop gains a profile may state per actuator or per bus (an actuator's own value wins), as the register
#: counts the servo's control table takes, written when torque comes on (robot.serial_group) and read back: the
#: registers they go to per servo family (Dynamixel X: RAM, so they are written at every enable)
GAIN_REGISTERS = {"x": {"position_p_gain": "Position_P_Gain", "position_d_gain": "Position_D_Gain",
                        "position_i_gain": "Position_I_Gain"},
                  "sts": {"position_p_gain": "P_Coefficient", "position_d_gain": "D_Coefficient",
                          "position_i_gain": "I_Coefficient"},
                  "scs": {"position_p_gain": "P_Coefficient", "position_d_gain": "D_Coefficient",
                          "position_i_gain": "I_Coefficient"}}
MAX_SUPPLY_V = 100.0        # V; above any servo bus or CAN drive supply this toolkit drives
WALK_GENERATORS = ("zmp", "froude")
#: [walk] numbers (retarget.gait.robot reads them): key -> (low, high, low bound open); absent keys take the
#: walk's defaults (several follow from the body: foot size, step width, foot lift)
WALK_NUMBERS = {
    "human_cadence": (30.0, 300.0, False),       # steps/min of the person the robot walks like (Froude-scaled)
    "step_scale": (0.0, 2.0, True),              # share of the Froude-scaled human step length
    "foot_width": (0.0, 0.5, True),              # m, sole width for the support polygon
    "foot_length": (0.0, 0.5, True),             # m, sole length the walk plans on (default: the feet, heel to toe
                                                 # tip; [body] foot_length sets the feet themselves)
    "zmp_margin": (0.0, 0.1, False),             # m, the least margin of the ZMP inside the support polygon
    "stance_knee_flexion": (0.0, 2.6, False),    # rad, anatomical; ZMP walkers stand and walk on bent knees
    "double_support": (0.0, 0.5, True),          # share of each step with both feet down (zmp)
    "foot_lift": (0.0, 0.3, True),               # m, swing foot height at mid-swing (zmp)
    "step_width": (0.0, 1.0, True),              # m, between the soles' centres (zmp; default as they stand)
    "preview": (0.2, 5.0, False),                # s of future ZMP the preview controller looks at (zmp)
    "max_turn": (0.0, 1.0, True),                # rad a foot may open in one step of a turn in place (zmp)
    "stand_time": (0.0, 5.0, False),             # s standing before the first step and after the last (zmp)
    "torque_share": (0.0, 1.0, True),            # share of each servo's torque (at its speed) a walk may ask (zmp)
    # the balance stabiliser (retarget.stabilizer): hip roll per m of measured ankle CoP offset, its low-pass, cap,
    "stabilizer_gain": (0.0, 20.0, False),       # rad/m
    "stabilizer_time": (0.0, 1.0, True),         # s
    "stabilizer_limit": (0.0, 0.5, False),       # rad
    "stabilizer_knee": (0.0, 1.0, False),        # share of each knee servo's sag under its torque given back
    "stabilizer_level": (0.0, 1.0, False),       # share of a swinging sole's measured roll levelled away per 0.05 s
}
#: [walk] switches: key -> what it turns on
WALK_SWITCHES = {"stabilizer": "the balance stabiliser on robot walks whose ankle servos report a torque",
                 "shaped_swing": "swing legs shaped for the servos' torque-speed line (zmp)"}
_ACTUATOR_KEYS = ("bus", "id", "model", "joint", "axis", "lower", "upper", "max_velocity", "position_p_gain",
                  "position_d_gain", "position_i_gain")


@dataclass
class BusSpec:
    name: str
    port: str
    protocol: str
    baud: int = 1_000_000
    options: dict = field(default_factory=dict)
    supply_v: float | None = None   # V the bus's supply gives every servo on it; None: not stated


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
    options: dict = field(default_factory=dict)   # keys the loader does not interpret (gains of a CAN drive, ...)
    gains: dict = field(default_factory=dict)     # position_p_gain / _d_ / _i_ -> register counts (see GAIN_REGISTERS)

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
    text: str = ""
    doc: tomlkit.TOMLDocument | None = None
    safety: SafetyPolicy = SafetyPolicy()
    walk: dict = field(default_factory=dict)      # the checked [walk] values given (see WALK_NUMBERS)
    smooth_goals: bool = False                    # [robot] smooth_goals: goals sent with their speed (robot.goal_speed)

    def actuator(self, name: str) -> Actuator:
        for a in self.actuators:
            if a.name == name:
                return a
        raise RobotError(f"profile {self.name!r} has no actuator {name!r}", self.path)

    def joint_actuators(self, joint: str) -> list[Actuator]:
        """Actuators of one joint in their listed (rotation) order."""
        j = self.skeleton.names[self.skeleton.index(joint)]
        return [a for a in self.actuators if a.joint == j]

    def section(self, name: str) -> dict:
        """A table this loader does not interpret (empty if absent)."""
        return self.raw.get(name, {})

    def line_of(self, table: str, key: str | None = None) -> int | None:
        """The line of ``[table]`` (dotted, e.g. ``calibration.elbow``), or of ``key`` inside it."""
        return line_of(self.text, table, key)

    def error(self, message: str, table: str | None = None, key: str | None = None) -> RobotError:
        """A :class:`RobotError` naming this profile's file and the line of ``table``/``key``."""
        return RobotError(message, self.path, self.line_of(table, key) if table else None)

    @property
    def limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(A,) lower and upper joint-angle limits of the actuators, rad."""
        return (np.array([a.lower for a in self.actuators]), np.array([a.upper for a in self.actuators]))


class _Checker:
    """Typed reads of a profile's values; each failure names the file, table and line."""

    def __init__(self, path, text):
        self.path, self.text = path, text

    def fail(self, msg, table=None, key=None):
        raise RobotError(msg, self.path, line_of(self.text, table, key) if table else None)

    def number(self, t: dict, table: str, key: str, default=None, *, lo=-math.inf, hi=math.inf, lo_open=False,
               integer=False):
        if key not in t:
            if default is None:
                self.fail(f"[{table}] needs {key!r}", table)
            return default
        v = t[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(f"{table}.{key} must be a number, got {v!r}", table, key)
        if not math.isfinite(v):   # before the whole-number check: int(inf) raises
            self.fail(f"{table}.{key} must be a finite number, got {v!r}", table, key)
        if integer and v != int(v):
            self.fail(f"{table}.{key} must be a whole number, got {v!r}", table, key)
        if (v <= lo if lo_open else v < lo) or v > hi:
            rng = f"{'above' if lo_open else 'at least'} {lo:g}" + (f" and at most {hi:g}" if hi < math.inf else "")
            self.fail(f"{table}.{key} = {v!r} is out of range: it must be {rng}", table, key)
        return int(v) if integer else float(v)

    def text_value(self, t: dict, table: str, key: str, default=None, choices=None) -> str:
        if key not in t:
            if default is None:
                self.fail(f"[{table}] needs {key!r}", table)
            return default
        v = t[key]
        if not isinstance(v, str):
            self.fail(f"{table}.{key} must be a string, got {v!r}", table, key)
        if choices and v not in choices:
            self.fail(f"{table}.{key} must be one of {', '.join(choices)}, got {v!r}", table, key)
        return v

    def switch(self, t: dict, table: str, key: str, default, what: str) -> bool:
        """A true/false key (``what`` it turns on, for the message); ``default`` where it is not given."""
        v = t.get(key, default)
        if not isinstance(v, bool):
            self.fail(f"{table}.{key} must be true or false ({what}), got {v!r}", table, key)
        return v

    def table(self, raw: dict, name: str) -> dict:
        t = raw.get(name, {})
        if not isinstance(t, dict):
            self.fail(f"{name} must be a table ([{name}]), got {t!r}")
        return t


def parse_profile(text: str, path: Path | None = None) -> Profile:
    """Check a profile's TOML text; every problem is a :class:`RobotError` naming the file and line."""
    try:
        doc = tomlkit.parse(text)
    except ParseError as e:
        raise RobotError(f"not valid TOML: {str(e).split(' at line')[0]}", path, e.line) from None
    raw = doc.unwrap()
    c = _Checker(path, text)
    robot = c.table(raw, "robot")
    name = str(robot.get("name", path.stem if path else "robot"))
    kind = c.text_value(robot, "robot", "kind", "humanoid", KINDS)
    safe = c.text_value(robot, "robot", "safe_state", "torque_off", SAFE_STATES)
    rate = c.number(robot, "robot", "rate_hz", 100.0, lo=0.0, lo_open=True, hi=MAX_RATE_HZ)
    smooth = c.switch(robot, "robot", "smooth_goals", False,
                      "each goal sent with the speed that reaches it in one loop period")

    body = c.table(raw, "body")
    height = c.number(body, "body", "height", 0.0, lo=0.05, hi=5.0) if "height" in body else None
    mass = c.number(body, "body", "mass", 0.0, lo=0.0, hi=1000.0)
    if "skeleton" in body:
        from rig.formats import read_skeleton  # a file format is a leaf module; import it only when asked

        base = path.parent if path else Path(".")
        try:
            skel = read_skeleton(base / c.text_value(body, "body", "skeleton"))
        except RigError as e:
            c.fail(f"body.skeleton: {e}", "body", "skeleton")
        if height is not None:
            skel = skel.scaled(height)
    else:
        loa = c.number(body, "body", "loa", 1, lo=0, hi=2, integer=True)
        try:
            skel = humanoid(loa, height)
        except RigError as e:
            c.fail(e.message, "body", "loa")
    if "foot_length" in body:
        from rig.feet import with_foot_length

        length = c.number(body, "body", "foot_length", lo=0.0, lo_open=True, hi=1.0)
        try:
            skel = with_foot_length(skel, length)
        except RigError as e:
            c.fail(f"body.foot_length: {e.message}", "body", "foot_length")

    buses = {}
    for bname, b in c.table(raw, "buses").items():
        table = f"buses.{bname}"
        if not isinstance(b, dict):
            c.fail(f"{table} must be a table", table)
        protocol = c.text_value(b, table, "protocol")
        if protocol not in PROTOCOLS and protocol not in CAN_PROTOCOLS:
            c.fail(f"{table}.protocol must be one of {', '.join([*PROTOCOLS, *CAN_PROTOCOLS])}, got {protocol!r}",
                   table, "protocol")
        if protocol in CAN_PROTOCOLS:
            c.text_value(b, table, "interface")
            port = ""
        else:
            port = c.text_value(b, table, "port")
        baud = c.number(b, table, "baud", 1_000_000, lo=1200, hi=20_000_000, integer=True)
        supply = (c.number(b, table, "supply_v", lo=0.0, lo_open=True, hi=MAX_SUPPLY_V) if "supply_v" in b
                  else None)
        buses[bname] = BusSpec(bname, port, protocol, baud, {k: v for k, v in b.items() if k not in _BUS_KEYS},
                               supply)

    actuators = []
    seen_ids = {}
    for aname, a in c.table(raw, "actuators").items():
        table = f"actuators.{aname}"
        if not isinstance(a, dict):
            c.fail(f"{table} must be a table", table)
        bus = c.text_value(a, table, "bus")
        if bus not in buses:
            c.fail(f"actuator {aname!r} is on bus {bus!r}, which is not in [buses]", table, "bus")
        aid = c.number(a, table, "id", lo=0, hi=252, integer=True)
        joint = c.text_value(a, table, "joint")
        if joint not in skel:
            c.fail(f"actuator {aname!r} drives unknown joint {joint!r}", table, "joint")
        axis = c.text_value(a, table, "axis", choices=tuple(AXES))
        key = (bus, aid)
        if key in seen_ids:
            c.fail(f"actuators {seen_ids[key]!r} and {aname!r} share id {aid} on bus {bus!r}", table, "id")
        seen_ids[key] = aname
        j = skel.index(joint)
        ax = AXES[axis][0]
        lower = c.number(a, table, "lower", float(skel.lower[j, ax]), lo=-4 * math.pi, hi=4 * math.pi)
        upper = c.number(a, table, "upper", float(skel.upper[j, ax]), lo=-4 * math.pi, hi=4 * math.pi)
        if lower > upper:
            c.fail(f"actuator {aname!r}: lower limit {lower} is above upper limit {upper}", table, "lower")
        mv = c.number(a, table, "max_velocity", 3.0, lo=0.0, lo_open=True, hi=MAX_VELOCITY)
        model = c.text_value(a, table, "model", "")
        if model and buses[bus].protocol in PROTOCOLS:
            _check_serial_model(c, model, buses[bus], table)
        gains = _gains(c, a, table, raw["buses"][bus], f"buses.{bus}", buses[bus].protocol, model)
        actuators.append(Actuator(aname, bus, aid, model, skel.names[j], axis, lower, upper, mv,
                                  {k: v for k, v in a.items() if k not in _ACTUATOR_KEYS}, gains))
    safety = safety_policy(c.table(raw, "safety"), path, text)
    walk = _walk(c, raw)
    return Profile(path, name, kind, safe, rate, skel, mass, buses, actuators, raw, text, doc, safety, walk=walk,
                   smooth_goals=smooth)


def _check_serial_model(c: _Checker, model: str, bus: BusSpec, table: str) -> None:
    """A servo model the toolkit knows, of the control table its bus's protocol drives: a model of another table
    (an XL-320 on a Protocol 2.0 bus of X-series servos) would be written at the wrong addresses."""
    from drivers.models import UnknownModelError, get_model
    from drivers.protocols import protocol as protocol_row

    try:
        m = get_model(model)
    except UnknownModelError as e:
        c.fail(str(e), table, "model")
    family = protocol_row(bus.protocol).family
    if m.family.name != family:
        why = (f"marionette simulates and scans {m.name.upper()}s but does not drive them"
               if bus.protocol in m.family.protocols else f"put it on a {m.family.protocols[0]} bus")
        c.fail(f"{table}.model {model!r} has the {m.family.name} control table, but bus {bus.name!r} "
               f"({bus.protocol}) drives {family} servos: {why}", table, "model")


def _gains(c: _Checker, a: dict, table: str, b: dict, btable: str, proto: str, model: str) -> dict:
    """The position-loop gains stated for one actuator (its own, else its bus's), checked against the register
    each goes to on that servo (whole counts within the register's range)."""
    stated = {k: (a, table) if k in a else (b, btable) for k in GAIN_REGISTERS["x"] if k in a or k in b}
    if not stated:
        return {}
    from drivers.models import UnknownModelError, get_model

    if proto in CAN_PROTOCOLS:
        t, where = next(iter(stated.values()))
        c.fail(f"{where}: position gains are for serial servos; a CAN drive's gains go in its own keys", where,
               next(iter(stated)))
    try:
        fam = get_model(model or PROTOCOLS[proto].default_model).family
    except UnknownModelError as e:
        c.fail(f"{table}.model: {e}", table, "model")
    regs = GAIN_REGISTERS.get(fam.name)
    out = {}
    for key, (t, where) in stated.items():
        reg = regs.get(key) if regs else None
        if reg is None or reg not in fam.table:
            c.fail(f"{where}.{key}: {fam.name} servos ({model or proto}) have no such gain register", where, key)
        size = fam.table[reg].size
        hi = (fam.value_range(reg) or (0, (1 << (8 * size)) - 1))[1]
        out[key] = c.number(t, where, key, lo=0, hi=hi, integer=True)
    return out


def _walk(c: _Checker, raw: dict) -> dict:
    """The [walk] table checked: known keys only, each a number in its range (or the generator's name); its
    ``[walk.fast]`` table (the settings a walk switches to where, as set, the servos slow it: retarget.gait.robot)
    takes the numbers and switches."""
    t = c.table(raw, "walk")
    out = {}
    for key, v in t.items():
        if key == "determinants":   # Determinants fields for the froude generator, checked by retarget.gait
            if not isinstance(v, dict):
                c.fail(f"walk.determinants must be a table ([walk.determinants]), got {v!r}", "walk", key)
            out[key] = dict(v)
        elif key == "fast":
            if not isinstance(v, dict):
                c.fail(f"walk.fast must be a table ([walk.fast]), got {v!r}", "walk", key)
            out[key] = {k: _walk_value(c, v, "walk.fast", k) for k in v}
        elif key == "generator":
            out[key] = c.text_value(t, "walk", key, choices=WALK_GENERATORS)
        else:
            out[key] = _walk_value(c, t, "walk", key, "generator, ", ", determinants, fast")
    return out


def _walk_value(c: _Checker, t: dict, table: str, key: str, before: str = "", after: str = ""):
    """One [walk] number or switch, checked (file:line)."""
    if key in WALK_SWITCHES:
        return c.switch(t, table, key, None, WALK_SWITCHES[key])
    if key in WALK_NUMBERS:
        lo, hi, lo_open = WALK_NUMBERS[key]
        return c.number(t, table, key, lo=lo, hi=hi, lo_open=lo_open)
    c.fail(f"unknown [{table}] key {key!r} (known: {before}{', '.join([*WALK_NUMBERS, *WALK_SWITCHES])}{after})",
           table, key)


def load_profile(path: str | os.PathLike) -> Profile:
    """Read and check a profile file (UTF-8 TOML); every problem is a :class:`RobotError` naming file and line."""
    path = Path(path)
    return parse_profile(read_text(path), path)
