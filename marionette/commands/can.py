"""`marionette sim can`, `marionette scan --can-interface ...` and `marionette can-motor {read,zero,move}`: MIT-mode
CAN motors from the shell.

`sim can` is registered by :mod:`.sim` and `scan --can-interface` calls :func:`scan_can` from :mod:`.serial`. The work
is in :mod:`drivers.can.tools` (serve, scan, read, zero); the move runs one motor as a
:class:`robot.mit_group.MitGroup`, so it gets the robot's joint and slew limits, its enable (refused on a fault,
holding the present position first) and its exit path (torque off, confirmed, with signals held back).

Why `can-motor` and not `servo read --can-interface`: `servo read PORT ID REGISTER` reads a named register in raw
units, and an MIT motor has no registers: every frame is a command answered by the whole state in SI units, and
zero and move have no serial counterpart. One sub-app with scan's `--can-interface/--can-channel/--vendor` reads as
what it is.
"""
from __future__ import annotations

import json
import sys
import time
from typing import Optional

import typer

__all__ = ["sim_can", "scan_can", "register", "can_app"]

can_app = typer.Typer(no_args_is_help=True, help="One MIT-mode CAN motor (Damiao DM, CubeMars AK): read its state, "
                                                 "set its zero, move it.")


def register(app: typer.Typer) -> None:
    app.add_typer(can_app, name="can-motor")


def sim_can(
    interface: str = typer.Option("udp_multicast", "--interface", help="python-can interface (udp_multicast crosses "
                                                                       "processes on loopback; virtual stays in one)"),
    channel: Optional[str] = typer.Option(None, "--channel", help="channel (udp_multicast: a multicast group)"),
    vendor: str = typer.Option("damiao-dm4310", "--vendor", help="motor model, e.g. damiao-dm4310, cubemars-ak80-9"),
    ids: str = typer.Option("1", "--ids", help="CAN ids, e.g. 1-12 or 1,3,5-7"),
    master_id: Optional[int] = typer.Option(None, "--master-id", help="one reply id for all (default: id + offset)"),
    fault: str = typer.Option("", "--fault", help="e.g. drop=0.01,corrupt=0.001,seed=1"),
) -> None:
    """Serve simulated MIT-mode motors until SIGINT or SIGTERM; the first line of output is JSON."""
    from drivers.can.tools import serve   # python-can only for the commands that need it

    raise typer.Exit(serve(interface, channel, vendor, ids, master_id=master_id, faults=fault))


def scan_can(
    can_interface: str = typer.Option(..., "--can-interface", help="python-can interface: socketcan, slcan, ..."),
    can_channel: Optional[str] = typer.Option(None, "--can-channel", help="e.g. can0"),
    vendor: str = typer.Option("damiao-dm4310", "--vendor", help="motor model"),
    ids: str = typer.Option("1-16", "--ids", help="CAN ids to ask"),
    as_json: bool = typer.Option(False, "--json", help="print a JSON list"),
) -> None:
    """Which MIT-mode motors answer (each is asked with exit-motor-mode, so they are torque off afterwards)."""
    from drivers.can.tools import scan

    found = scan(can_interface, can_channel, vendor, ids)
    if as_json:
        print(json.dumps(found))
    else:
        for row in found:
            print(f"id {row['id']:>4}  reply {row['reply_id']:#05x}  {row['position']:+.4f} rad  {row['error']}")
        if not found:
            print("no motor answered", file=sys.stderr)


# The options every can-motor command takes. --vendor has no default: a wrong model scales every value wrongly.
INTERFACE = typer.Option(..., "--can-interface", help="python-can interface: socketcan, slcan, gs_usb, pcan, "
                                                     "udp_multicast, virtual, ...")
CHANNEL = typer.Option(None, "--can-channel", help="e.g. can0, /dev/ttyACM0 (slcan), a multicast group")
VENDOR = typer.Option(..., "--vendor", help="motor model, e.g. damiao-dm4310, cubemars-ak80-9")
BITRATE = typer.Option(1_000_000, "--bitrate", min=1, help="bits/s")
MASTER_ID = typer.Option(None, "--master-id", min=0, max=0x7FF, help="the one reply id every motor answers on "
                                                                    "(default: id + --reply-id-offset)")
OFFSET = typer.Option(None, "--reply-id-offset", min=0, max=0x7FF, help="reply id = id + this (default: the "
                                                                       "vendor's, 0x80)")
MOTOR_ID = typer.Argument(..., metavar="ID", help="the motor's CAN id")


def _print_state(row: dict, as_json: bool, **extra) -> None:
    if as_json:
        print(json.dumps({**extra, **row}))
        return
    temps = "  ".join(f"{what} {row[k]:.0f} degC" for what, k in (("MOSFET", "t_mos"), ("rotor", "t_rotor"))
                      if row[k] is not None)
    print(f"id {row['id']}  {row['position']:+.4f} rad  {row['velocity']:+.3f} rad/s  {row['torque']:+.3f} N*m  "
          f"{temps}  {row['error']} (code {row['error_code']:#x})")


@can_app.command("read")
def can_read(motor_id: int = MOTOR_ID, can_interface: str = INTERFACE, can_channel: Optional[str] = CHANNEL,
             vendor: str = VENDOR, bitrate: int = BITRATE, master_id: Optional[int] = MASTER_ID,
             reply_id_offset: Optional[int] = OFFSET, as_json: bool = typer.Option(False, "--json")):
    """Position (rad), velocity (rad/s), torque (N*m), temperatures and error code of one motor. Asked with
    exit-motor-mode: nothing is enabled, and a motor left in motor mode is torque off afterwards."""
    from drivers.can import tools

    _print_state(tools.read(can_interface, can_channel, vendor, motor_id, bitrate=bitrate, master_id=master_id,
                            reply_id_offset=reply_id_offset), as_json)


@can_app.command("zero")
def can_zero(motor_id: int = MOTOR_ID, can_interface: str = INTERFACE, can_channel: Optional[str] = CHANNEL,
             vendor: str = VENDOR, bitrate: int = BITRATE, master_id: Optional[int] = MASTER_ID,
             reply_id_offset: Optional[int] = OFFSET,
             yes: bool = typer.Option(False, "--yes", help="really move the motor's origin to where it is now"),
             as_json: bool = typer.Option(False, "--json")):
    """Torque off, then the present position becomes the motor's zero (every calibration made against the old
    zero is off by the difference afterwards)."""
    from drivers.can import tools
    from drivers.can.vendors import vendor as vendor_row

    row = vendor_row(vendor)
    tools.check_id(row, motor_id, master_id=master_id, reply_id_offset=reply_id_offset)
    if not yes:
        raise tools.CanError(f"zero moves motor {motor_id}'s origin to where it is now: add --yes to do it; "
                             f"nothing was sent")
    _print_state(tools.zero(can_interface, can_channel, vendor, motor_id, bitrate=bitrate, master_id=master_id,
                            reply_id_offset=reply_id_offset), as_json)


@can_app.command("move")
def can_move(motor_id: int = MOTOR_ID,
             goal: float = typer.Option(..., "--to", help="goal position, rad"),
             lower: float = typer.Option(..., "--lower", help="lowest position the joint may take, rad"),
             upper: float = typer.Option(..., "--upper", help="highest position the joint may take, rad"),
             max_velocity: float = typer.Option(1.0, "--max-velocity", min=0.001,
                                                help="ramp speed, rad/s"),
             kp: float = typer.Option(10.0, "--kp", min=0.001, help="stiffness, N*m/rad (start low)"),
             kd: float = typer.Option(1.0, "--kd", min=0.0, help="damping, N*m*s/rad"),
             hold: float = typer.Option(1.0, "--hold", min=0.0, max=3600.0, help="seconds to hold the goal"),
             rate: float = typer.Option(200.0, "--rate", min=1.0, max=2000.0, help="commands per second"),
             can_interface: str = INTERFACE, can_channel: Optional[str] = CHANNEL, vendor: str = VENDOR,
             bitrate: int = BITRATE, master_id: Optional[int] = MASTER_ID, reply_id_offset: Optional[int] = OFFSET,
             as_json: bool = typer.Option(False, "--json")):
    """Enable, ramp from the present position to --to at --max-velocity, hold for --hold seconds, then exit motor
    mode. Torque is off on every way out (end, Ctrl-C, SIGTERM, an error); the state printed is read after."""
    from drivers.can import tools
    from drivers.can.vendors import vendor as vendor_row
    from robot.mit_group import MitGroup
    from robot.profile import Actuator, BusSpec

    row = vendor_row(vendor)
    tools.check_id(row, motor_id, master_id=master_id, reply_id_offset=reply_id_offset)
    for field, value, option in (("p", goal, "--to"), ("p", lower, "--lower"), ("p", upper, "--upper"),
                                 ("v", max_velocity, "--max-velocity"), ("kp", kp, "--kp"), ("kd", kd, "--kd")):
        tools.check_range(row, field, value, option)
    if not lower < upper:
        raise tools.CanError(f"--lower {lower:g} must be below --upper {upper:g} rad; nothing was sent")
    if not lower <= goal <= upper:
        raise tools.CanError(f"--to {goal:g} rad is outside --lower/--upper {lower:g}..{upper:g}; nothing was sent")
    options = {"interface": can_interface, "channel": can_channel, "bitrate": bitrate, "vendor": row.name,
               "kp": kp, "kd": kd, "master_id": master_id, "reply_id_offset": reply_id_offset}
    name = f"motor {motor_id}"
    bus_name = " ".join(str(x) for x in (can_interface, can_channel) if x)    # errors say "bus 'socketcan can0'"
    group = MitGroup(BusSpec(bus_name, "", "mit-can", options=options),
                     [Actuator(name, can_interface, motor_id, row.name, "", "y", lower, upper, max_velocity)])
    period = 1.0 / rate
    # Checked before the exit path is armed: a motor that never answered cannot confirm torque off, and that
    # error would hide this one.
    try:
        present = group.check()[0]["position"]     # exit-motor-mode: answers without enabling
        if not lower <= present <= upper:
            raise tools.CanError(f"{name} is at {present:+.4f} rad, outside --lower/--upper {lower:g}..{upper:g}: "
                                 f"move it inside by hand or widen them; nothing was enabled")
    except BaseException:
        group.close()
        raise
    with group:      # SIGTERM unwinds as Ctrl-C; torque off (read back, retried) on every way out
        group.enable()                              # holds the present position first: no jump
        print(f"{name}: {present:+.4f} -> {goal:+.4f} rad at {max_velocity:g} rad/s, then holding {hold:g} s",
              file=sys.stderr)
        # each write steps at most max_velocity * dt towards the goal (the slew limit clamps it): that is the ramp
        while group.write([goal], clamp=True)[0] != goal:
            time.sleep(period)
        end = time.monotonic() + hold
        while time.monotonic() < end:               # the goal again each period: a fault or silence is noticed
            time.sleep(min(period, max(0.0, end - time.monotonic())))
            group.write([goal])
        group.disable()                             # confirmed torque off, or an error naming the motor
        after = group.bus.disable([motor_id]).get(motor_id)   # the state to print (torque off: only FD asks)
    if after is None:
        print(f"{name}: torque off; its state after the move was not read (no reply)", file=sys.stderr)
    else:
        _print_state(tools.state(row, motor_id, after), as_json, goal=goal)
