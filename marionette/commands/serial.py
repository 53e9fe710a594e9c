"""`marionette scan`, `marionette servo read|write`, `marionette calibrate`: the serial buses from the shell."""
from __future__ import annotations

import json
import queue
import sys
import threading
import time
from contextlib import ExitStack
from dataclasses import replace
from pathlib import Path
from typing import Optional

import numpy as np
import typer

from drivers import Bus, BusError, open_bus
from drivers.calibration import (JointCalibration, capture_range, centre_seam, read_calibration, read_lerobot_json,
                                 write_calibration, write_lerobot_json)
from drivers.models import get_family
from drivers.motors import Joint, MotorGroup, default_calibration
from drivers.protocols import PROTOCOLS, protocol_names
from drivers.protocols import protocol as protocol_row

servo_app = typer.Typer(no_args_is_help=True, help="Read or write one register of one servo, by register name.")

PROTOCOL_HELP = " | ".join(protocol_names())


def register(app: typer.Typer) -> None:
    app.command("scan")(scan)
    app.add_typer(servo_app, name="servo")
    app.command("calibrate")(calibrate)


def _protocol(p: str) -> str:
    return protocol_row(p).name   # a one-line error listing the known ones


def candidate_bauds(protocol: str) -> list[int]:
    """The baud rates a servo of ``protocol`` can be set to, as the SDK can open them, fastest first."""
    row = protocol_row(protocol)
    sdk = row.sdk_bauds   # a family's nominal rate within 3 % of one of these is reached through it
    out = []
    for b in get_family(row.family).baud.values():
        near = min(sdk, key=lambda s: abs(s - b))
        if abs(near - b) <= 0.03 * b and near not in out:
            out.append(near)
    return sorted(out, reverse=True)


def parse_ids(text: str) -> list[int]:
    """'1-6,9' -> [1, 2, 3, 4, 5, 6, 9]."""
    ids = []
    try:
        for part in text.split(","):
            a, _, b = part.strip().partition("-")
            ids += list(range(int(a), int(b or a) + 1))
    except ValueError:
        raise BusError(f"--ids wants numbers and ranges like 1-6,9, got {text!r}") from None
    if not ids or min(ids) < 0 or max(ids) > 252:
        raise BusError(f"--ids must lie in 0..252, got {text!r}")
    return ids


_SAID: set[str] = set()


def _open(port: str, protocol: str, baud: int) -> Bus:
    """open_bus, and its advice about the port (a slow USB latency timer) on stderr, once a process."""
    bus = open_bus(port, protocol, baud)
    for note in bus.notes:
        if note not in _SAID:
            _SAID.add(note)
            print(f"note: {note}", file=sys.stderr)
    return bus


def _probe(port: str, protocol: str, baud: int, ids, warn: bool = False) -> list[dict]:
    with _open(port, protocol, baud) as bus:
        rows = bus.scan(ids)
        if warn:
            for problem in bus.scan_problems:
                print(f"marionette: {problem}", file=sys.stderr)
        return rows


def _hint(port: str, protocol: str, baud: int, ids) -> str:
    """Why nothing answered: another protocol at this baud, or this protocol at another baud."""
    few = [i for i in ids if i <= 20] or list(ids)[:20]
    for b in candidate_bauds(protocol):
        if b != baud and _probe(port, protocol, b, few):
            return f"servos there answer at {b} baud: use --baud {b}"
    for other in PROTOCOLS:
        if other == protocol:
            continue
        try:
            rows = _probe(port, other, baud, few)
        except BusError:
            continue
        if any(not r["model"].startswith("unknown") for r in rows):  # Dynamixel 1.0 and Feetech share packets
            return f"servos there answer {other}, not {protocol}: use --protocol {other}"
    return "check power and cabling, and the IDs you asked for (--ids)"


def scan(port: str = typer.Option(..., "--port", help="Device path, pty path or sim:// URL"),
         protocol: str = typer.Option(..., "--protocol", help=PROTOCOL_HELP),
         baud: int = typer.Option(1_000_000, "--baud", help="Baud rate"),
         all_bauds: bool = typer.Option(False, "--all-bauds", help="Try every baud rate the servos can be set to"),
         ids: str = typer.Option("0-252", "--ids", help="IDs to ping, e.g. 1-20 or 1,3,5"),
         as_json: bool = typer.Option(False, "--json", help="Print a JSON list")):
    """Ping every ID and list the servos that answer: id, model, model number."""
    protocol = _protocol(protocol)
    id_list = parse_ids(ids)
    rows = []
    for b in (candidate_bauds(protocol) if all_bauds else [baud]):
        if all_bauds:
            print(f"scanning {port} at {b} baud ...", file=sys.stderr)
        found = _probe(port, protocol, b, id_list, warn=True)
        rows += [dict(r, baud=b) for r in found] if all_bauds else found
    if as_json:
        print(json.dumps(rows))
    else:
        for r in rows:
            print(f"ID {r['id']:3d}  {r['model']:<12} model_number {r['model_number']}"
                  + (f"  {r['baud']} baud" if all_bauds else ""))
    if not rows:
        print(f"marionette: no servo answered on {port} ({protocol}"
              f"{'' if all_bauds else f', {baud} baud'}): {_hint(port, protocol, baud, id_list)}", file=sys.stderr)


@servo_app.command("read")
def servo_read(port: str = typer.Argument(..., help="Device path, pty path or sim:// URL"),
               id: int = typer.Argument(..., help="Servo ID"),
               register: str = typer.Argument(..., help="Register name, e.g. Present_Position"),
               protocol: str = typer.Option(..., "--protocol", help=PROTOCOL_HELP),
               baud: int = typer.Option(1_000_000, "--baud"),
               as_json: bool = typer.Option(False, "--json")):
    """Print one register of one servo (signed registers come back signed)."""
    with _open(port, _protocol(protocol), baud) as bus:
        name, _ = bus.reg(register)
        value = bus.read(id, name)
    print(json.dumps({"id": id, "register": name, "value": value}) if as_json else value)


@servo_app.command("write")
def servo_write(port: str = typer.Argument(..., help="Device path, pty path or sim:// URL"),
                id: int = typer.Argument(..., help="Servo ID"),
                register: str = typer.Argument(..., help="Register name, e.g. Goal_Position"),
                value: int = typer.Argument(..., help="Raw register value"),
                protocol: str = typer.Option(..., "--protocol", help=PROTOCOL_HELP),
                baud: int = typer.Option(1_000_000, "--baud")):
    """Write one register of one servo; a goal outside the servo's own position limits is refused before sending."""
    with _open(port, _protocol(protocol), baud) as bus:
        name, _ = bus.reg(register)
        if name == "Goal_Position":
            t = bus.family.table
            lo_name, hi_name = ("Min_Position_Limit", "Max_Position_Limit") if "Min_Position_Limit" in t else \
                ("CW_Angle_Limit", "CCW_Angle_Limit")
            lo, hi = bus.read(id, lo_name), bus.read(id, hi_name)
            extended = bus.family.name == "x" and bus.read(id, "Operating_Mode") == 4  # multi-turn: no limits
            if not extended and hi > lo and not lo <= value <= hi:
                raise BusError(f"Goal_Position {value} is outside ID {id}'s limits {lo}..{hi} "
                               f"({lo_name}/{hi_name}); nothing was sent")
        bus.write(id, name, value)
    print(f"ID {id} {name} = {value}", file=sys.stderr)


# ---- calibrate ------------------------------------------------------------------------------------------------

class Lines:
    """stdin lines on a thread, so the bus can be sampled while a person moves the joints (EOF reads as Enter).

    A line is read only once one is asked for, so what comes in answers the prompt on screen, not an earlier one.
    """

    def __init__(self, stream):
        self.q: queue.Queue = queue.Queue()
        self.want = threading.Semaphore(0)
        self.asked = False
        threading.Thread(target=self._pump, args=(stream,), daemon=True).start()

    def _pump(self, stream):
        while True:
            self.want.acquire()
            try:
                line = stream.readline()
            except (OSError, ValueError):
                line = ""
            self.q.put(line)
            if not line:
                return

    def get(self, timeout: float) -> str | None:
        """The next line (``""`` at end of input), or None if none came within ``timeout`` s."""
        if not self.asked:
            self.asked = True
            self.want.release()
        try:
            line = self.q.get(timeout=timeout)
        except queue.Empty:
            return None
        self.asked = False
        return line


def _say(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _groups(profile, bus_name):
    """(spec, [actuators]) per bus of the profile that calibrate works on."""
    out = []
    for name, spec in profile.buses.items():
        if bus_name and name != bus_name:
            continue
        if spec.protocol not in PROTOCOLS:
            continue
        acts = [a for a in profile.actuators if a.bus == name]
        if acts:
            out.append((spec, acts))
    if not out:
        raise BusError(f"profile {profile.name!r} has no serial bus{f' named {bus_name!r}' if bus_name else ''} "
                       "with actuators to calibrate")
    return out


def _zero_homing(bus: Bus, acts) -> None:
    """Homing_Offset 0 (torque off) so capture sees the encoders' own readings."""
    if protocol_row(bus.protocol).homing_sign is None:
        return
    ids = [a.id for a in acts]
    bus.torque(ids, False)
    have = bus.sync_read(ids, "Homing_Offset")
    for a, h in zip(acts, have):
        if h:
            bus.write(a.id, "Homing_Offset", 0)


def calibrate(profile_path: Path = typer.Argument(..., metavar="PROFILE", help="Robot or puppet profile (TOML)"),
              bus_name: Optional[str] = typer.Option(None, "--bus", help="Only this bus of the profile"),
              yes: bool = typer.Option(False, "--yes", "-y", help="Write the result without asking"),
              rate: float = typer.Option(50.0, "--rate", help="Sampling rate while capturing, Hz"),
              import_lerobot: Optional[Path] = typer.Option(None, "--import-lerobot",
                                                            help="Take the calibration from LeRobot's JSON instead"),
              export_lerobot: Optional[Path] = typer.Option(None, "--export-lerobot",
                                                            help="Write the profile's calibration as LeRobot JSON")):
    """Capture each joint's zero, direction and range by hand (torque off), and write them into the profile."""
    from rig.profile import load_profile

    profile = load_profile(profile_path)
    if export_lerobot is not None:
        cals = read_calibration(profile_path)
        names = [a.name for a in profile.actuators if a.name in cals]
        if not names:
            raise BusError(f"{profile_path}: has no [calibration.*] tables to export")
        write_lerobot_json(export_lerobot, {n: cals[n] for n in names}, {a.name: a.id for a in profile.actuators})
        _say(f"wrote {len(names)} calibrations to {export_lerobot}")
        return
    if import_lerobot is not None:
        cals, ids = read_lerobot_json(import_lerobot)
        by_id = {(a.id): a.name for a in profile.actuators}
        mapped = {}
        for name, c in cals.items():
            target = name if any(a.name == name for a in profile.actuators) else by_id.get(ids[name])
            if target is None:
                raise BusError(f"{import_lerobot}: motor {name!r} (ID {ids[name]}) matches no actuator of "
                               f"{profile_path} by name or ID")
            mapped[target] = c
        write_calibration(profile_path, mapped)
        _say(f"wrote {len(mapped)} calibrations from {import_lerobot} into {profile_path}")
        return

    lines = Lines(sys.stdin)
    old = read_calibration(profile_path)
    result: dict[str, JointCalibration] = {}
    with ExitStack() as stack:
        groups = []
        for spec, acts in _groups(profile, bus_name):
            bus = _open(spec.port, spec.protocol, spec.baud)
            joints = [Joint(a.name, a.id, a.lower, a.upper, a.max_velocity, None, a.model) for a in acts]
            group = stack.enter_context(MotorGroup(bus, joints, "torque_off"))  # every way out: torque off
            group.check()
            group.disable()
            groups.append((group, acts))
        for group, acts in groups:
            _zero_homing(group.bus, acts)
            result.update(_capture(group, acts, old, lines, rate))
        _say("\n".join(_summary(profile, result)))
        if not yes:
            _say(f"write this calibration into {profile_path}? [y/N]")
            answer = lines.get(timeout=3600.0) or ""
            if answer.strip().lower() not in ("y", "yes"):
                _say("not written (the servos' Homing_Offset is 0 until the profile is used again)")
                return
        for group, acts in groups:
            for a in acts:  # the seam goes to the middle of the arc the joint never visits, in the servo itself
                if result[a.name].homing_offset:
                    group.bus.write(a.id, "Homing_Offset", result[a.name].homing_offset)
    write_calibration(profile_path, result)
    _say(f"wrote calibration of {len(result)} actuators into {profile_path}")


def _wait_sampling(group: MotorGroup, lines: Lines, rate: float, samples: list, show=None) -> str:
    """Sample positions until a line arrives; one more sample after it (the pose the person confirmed)."""
    period = 1.0 / rate
    last_show = 0.0
    while True:
        line = lines.get(timeout=period)
        samples.append(group.read_ticks())
        if line is not None:
            return line
        if show and time.monotonic() - last_show > 0.5:
            last_show = time.monotonic()
            show(samples)


def _capture(group: MotorGroup, acts, old, lines: Lines, rate: float) -> dict[str, JointCalibration]:
    names = group.names
    n = len(names)
    proto = group.bus.protocol
    defaults = [default_calibration(proto, a.model) for a in acts]
    if group.bus.family.name == "x":  # extended position mode (4) counts turns: its readings never wrap
        modes = group.bus.sync_read(group.ids, "Operating_Mode")
        defaults = [replace(d, wraps_at=0) if m == 4 else d for d, m in zip(defaults, modes)]
    wraps = np.array([d.wraps_at for d in defaults])

    _say(f"[1/3] zero: put every joint of {', '.join(names)} at its zero pose (0 rad in the profile), "
         "then press Enter")
    s = []
    _wait_sampling(group, lines, rate, s)
    zero = s[-1].astype(np.int64)

    _say("[2/3] direction: move each joint a little toward its upper limit (positive angle), then press Enter")
    s = []
    _wait_sampling(group, lines, rate, s)
    moved = s[-1].astype(np.int64) - zero
    half = np.maximum(wraps, 1) // 2
    moved = np.where(wraps > 0, (moved + half) % np.maximum(wraps, 1) - half, moved)
    direction = np.where(moved > 0, 1, -1)
    kept = np.abs(moved) < 20  # too little motion to tell: keep what the profile had
    for k in np.nonzero(kept)[0]:
        direction[k] = old[names[k]].direction if names[k] in old else 1
        _say(f"      {names[k]} barely moved ({moved[k]:+d} ticks); keeping direction {direction[k]:+d}")

    _say("[3/3] range: move each joint through its whole travel; press Enter at any pose to sample it, "
         "type done and Enter when finished")
    samples = [zero, s[-1]]

    def show(smp):
        lo, hi = capture_range(np.array(smp), wraps)
        span = np.where(wraps > 0, (hi - lo) % np.maximum(wraps, 1), hi - lo)
        _say("      " + "  ".join(f"{names[k]} {span[k]}" for k in range(n)) + "  (ticks of travel so far)")

    while True:
        line = _wait_sampling(group, lines, rate, samples, show)
        show(samples)
        if line == "" or line.strip().lower() in ("done", "d", "q"):
            break
    lo, hi = capture_range(np.array(samples), wraps)
    out = {}
    sign = protocol_row(proto).homing_sign
    for k, a in enumerate(acts):
        d = defaults[k]
        c = JointCalibration(zero=int(zero[k]), direction=int(direction[k]), range_min=int(lo[k]), range_max=int(hi[k]),
                             homing_offset=0, ticks_per_rev=d.ticks_per_rev, wraps_at=d.wraps_at)
        out[a.name] = centre_seam(c, sign) if sign is not None else c
    return out


def _summary(profile, cals) -> list[str]:
    rows = ["actuator            zero  dir  range (ticks)   travel (rad)        profile limits (rad)"]
    for a in profile.actuators:
        c = cals.get(a.name)
        if c is None:
            continue
        lo, hi = c.angles()
        warn = "  <- profile limits exceed the travel" if a.lower < lo - 1e-3 or a.upper > hi + 1e-3 else ""
        rows.append(f"{a.name:<18} {c.zero:5d}  {c.direction:+d}  {c.range_min:5d}..{c.range_max:<5d}  "
                    f"{lo:+.3f}..{hi:+.3f}     {a.lower:+.3f}..{a.upper:+.3f}{warn}")
    return rows
