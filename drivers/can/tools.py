"""What the command line does with MIT-mode CAN motors: serve simulated ones, scan a bus for real ones, and read or
zero one motor (the move, which needs the robot's limits and exit path, is ``marionette can-motor move``)."""
from __future__ import annotations

import json
import signal
import sys
import threading

from ..sim.bus import parse_ids
import math

from .errors import CanError, NoReply
from .mit import Reply
from .mit_bus import MitBus
from .sim.endpoint import SimMitBus
from .transport import LOOPBACK_GROUP
from .vendors import Vendor
from .vendors import vendor as vendor_row

MAX_STANDARD_ID = 0x7FF


def can_ids(spec) -> list[int]:
    """``"1-12"``, ``"1,3,5-7"`` or ints -> sorted standard CAN ids."""
    return parse_ids(spec, 1, 0x7FF, "CAN")


def serve(interface: str = "udp_multicast", channel=None, vendor: str = "damiao-dm4310", ids="1", *,
          master_id: int | None = None, reply_id_offset: int | None = None, faults: str = "", out=None,
          stop: threading.Event | None = None) -> int:
    """Simulated motors on ``interface``/``channel`` until SIGINT or SIGTERM (or until ``stop`` is set, for a caller
    that serves from a thread); prints one JSON line first, flushed, ``{"interface", "channel", "vendor", "ids",
    "reply_id_offset", "master_id"}`` (reply id = motor id + reply_id_offset, or master_id for all), returns 0."""
    out = out or sys.stdout
    row = vendor_row(vendor)
    ids = can_ids(ids)
    if interface == "udp_multicast":
        channel = channel or LOOPBACK_GROUP
    sim = SimMitBus(interface, channel, row, ids, master_id=master_id, reply_id_offset=reply_id_offset,
                    faults=faults)
    stop = stop or threading.Event()
    old = {}
    if threading.current_thread() is threading.main_thread():
        old = {sig: signal.signal(sig, lambda *_: stop.set()) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        line = {"interface": interface, "channel": channel, "vendor": row.name, "ids": ids,
                "reply_id_offset": None if master_id is not None else sim.reply_id_offset, "master_id": master_id}
        print(json.dumps(line), file=out, flush=True)
        sim.serve(stop)
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
        sim.close()
    return 0


def scan(interface: str, channel=None, vendor: str = "damiao-dm4310", ids="1-16", *, bitrate: int = 1_000_000,
         master_id: int | None = None, reply_id_offset: int | None = None, timeout: float = 0.05) -> list[dict]:
    """The motors that answer among ``ids``: ``[{"id", "reply_id", "position", "error"}, ...]``.

    Each id is asked with exit-motor-mode, the one frame every MIT motor answers that moves nothing: a motor that
    answers is torque off afterwards."""
    row = vendor_row(vendor)
    if interface == "udp_multicast":
        channel = channel or LOOPBACK_GROUP
    ids = can_ids(ids)
    with MitBus(dict.fromkeys(ids, row), interface=interface, channel=channel, bitrate=bitrate,
                master_id=master_id, reply_id_offset=reply_id_offset, timeout=timeout) as bus:
        replies = bus.disable(ids)
        return [{"id": i, "reply_id": bus.reply_id(i), "position": replies[i].p, "error": row.describe(replies[i].err)}
                for i in ids if i in replies]


def check_id(row: Vendor, motor_id: int, *, master_id: int | None = None, reply_id_offset: int | None = None) -> int:
    """``motor_id`` if ``row``'s motor can have it: a standard id whose reply id (id + offset, unless one
    ``master_id`` answers for all) is a standard id too; else one :class:`CanError` line."""
    offset = 0 if master_id is not None else (row.reply_id_offset if reply_id_offset is None else int(reply_id_offset))
    top = MAX_STANDARD_ID - offset
    if not 1 <= int(motor_id) <= top:
        why = f" (its reply id, id + {offset:#x}, must be a standard 11-bit id too)" if offset else ""
        raise CanError(f"CAN id {motor_id} is outside {row.name}'s range 1..{top:#x}{why}; nothing was sent")
    return int(motor_id)


def check_range(row: Vendor, name: str, value: float, option: str) -> float:
    """``value`` if it lies inside the vendor's range for field ``name`` (p, v, t, kp, kd); else one line naming
    ``option``. The CLI refuses rather than clamps: a user who typed the number should learn it cannot be sent."""
    lo, hi = row.range(name)
    if not lo <= float(value) <= hi:
        raise CanError(f"{option} {value:g} is outside {row.name}'s range {lo:g}..{hi:g}; nothing was sent")
    return float(value)


def state(row: Vendor, motor_id: int, reply: Reply) -> dict:
    """A reply as JSON-ready SI values: ``{"id", "position" rad, "velocity" rad/s, "torque" N*m, "t_mos", "t_rotor"
    degC (None where the layout has none), "error_code", "error" (its meaning), "fault"}``."""
    def temp(x):
        return None if math.isnan(x) else x
    return {"id": motor_id, "position": reply.p, "velocity": reply.v, "torque": reply.t, "t_mos": temp(reply.t_mos),
            "t_rotor": temp(reply.t_rotor), "error_code": reply.err, "error": row.describe(reply.err),
            "fault": row.is_fault(reply.err)}


def _one_motor(interface, channel, vendor, motor_id, bitrate, master_id, reply_id_offset, timeout):
    """A bus with just ``motor_id``, every argument checked before the bus is opened."""
    row = vendor_row(vendor)
    motor_id = check_id(row, motor_id, master_id=master_id, reply_id_offset=reply_id_offset)
    if interface == "udp_multicast":
        channel = channel or LOOPBACK_GROUP
    bus = MitBus({motor_id: row}, interface=interface, channel=channel, bitrate=bitrate, master_id=master_id,
                 reply_id_offset=reply_id_offset, timeout=timeout)
    return row, motor_id, bus


def _answer(bus: MitBus, motor_id: int, replies: dict, interface, channel) -> Reply:
    if motor_id not in replies:
        where = f"{interface}" + (f" {channel}" if channel else "")
        raise NoReply(f"CAN motor {motor_id} did not answer on reply id {bus.reply_id(motor_id):#x} ({where}); "
                      f"check power, bitrate, the id and --vendor")
    return replies[motor_id]


def read(interface: str, channel=None, vendor: str = "damiao-dm4310", motor_id: int = 1, *,
         bitrate: int = 1_000_000, master_id: int | None = None, reply_id_offset: int | None = None,
         timeout: float = 0.05) -> dict:
    """One motor's :func:`state`, asked with exit-motor-mode as :func:`scan` does: nothing is enabled, and a motor
    that was in motor mode is torque off afterwards (MIT mode has no query that leaves the mode alone)."""
    row, motor_id, bus = _one_motor(interface, channel, vendor, motor_id, bitrate, master_id, reply_id_offset, timeout)
    with bus:
        return state(row, motor_id, _answer(bus, motor_id, bus.disable([motor_id]), interface, channel))


def zero(interface: str, channel=None, vendor: str = "damiao-dm4310", motor_id: int = 1, *,
         bitrate: int = 1_000_000, master_id: int | None = None, reply_id_offset: int | None = None,
         timeout: float = 0.05) -> dict:
    """Torque off, then the present position becomes the motor's zero; returns its :func:`state` after (position
    near 0). Exit-motor-mode first: Damiao's firmware sets the zero only out of motor mode, and a joint held at its
    old goal would jump once its origin moved."""
    row, motor_id, bus = _one_motor(interface, channel, vendor, motor_id, bitrate, master_id, reply_id_offset, timeout)
    with bus:
        _answer(bus, motor_id, bus.disable([motor_id]), interface, channel)
        return state(row, motor_id, _answer(bus, motor_id, bus.set_zero([motor_id]), interface, channel))
