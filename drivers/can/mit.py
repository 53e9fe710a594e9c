"""The MIT-mode ("mini cheetah") codec: SI values <-> the 8-byte command and reply frames.

Each value travels as an unsigned integer ``u = (x - min) * (2^bits - 1) / (max - min)`` over the vendor's range.
A value outside the range is clamped here, and reported, before anything is packed: an out-of-range number must never
wrap around inside its 12- or 16-bit field (a torque of +11 N*m packed naively on a +-10 N*m motor reads as -10).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import CanError
from .vendors import COMMAND_LAYOUT, REPLY_LAYOUTS, Vendor

FIELDS = ("p", "v", "kp", "kd", "t")


@dataclass(frozen=True)
class Command:
    """One MIT command: position rad, velocity rad/s, kp N*m/rad, kd N*m*s/rad, feed-forward torque N*m."""

    p: float = 0.0
    v: float = 0.0
    kp: float = 0.0
    kd: float = 0.0
    t: float = 0.0


@dataclass(frozen=True)
class Reply:
    """A decoded reply: motor id (as the reply says it), position rad, velocity rad/s, torque N*m, MOSFET and rotor
    temperatures degC (NaN where the layout has none), the motor's error code."""

    id: int
    p: float
    v: float
    t: float
    t_mos: float
    t_rotor: float
    err: int


def to_uint(x: float, lo: float, hi: float, bits: int) -> int:
    """``x`` (already inside [lo, hi]) as a ``bits``-wide unsigned field."""
    if not lo <= x <= hi:
        raise CanError(f"internal: {x} outside {lo}..{hi} reached the packer (clamp first)")
    return int(round((x - lo) * ((1 << bits) - 1) / (hi - lo)))


def from_uint(u: int, lo: float, hi: float, bits: int) -> float:
    return u * (hi - lo) / ((1 << bits) - 1) + lo


def resolution(vendor: Vendor, name: str, layout=COMMAND_LAYOUT) -> float:
    """One step of field ``name`` in SI units."""
    bits = {f: b for f, _, b in layout}[name]
    lo, hi = vendor.range(name)
    return (hi - lo) / ((1 << bits) - 1)


def clamp_command(vendor: Vendor, cmd: Command) -> tuple[Command, list[str]]:
    """``cmd`` inside the vendor's ranges, and one line per value that had to move (empty when none did).
    NaN is refused: there is no nearest legal value to it."""
    values, report = {}, []
    for name in FIELDS:
        x = float(getattr(cmd, name))
        if math.isnan(x):
            raise CanError(f"{vendor.name}: command {name} is NaN; nothing was sent")
        lo, hi = vendor.range(name)
        y = min(max(x, lo), hi)
        if y != x:
            report.append(f"{vendor.name}: {name} {x:g} outside {lo:g}..{hi:g}, clamped to {y:g}")
        values[name] = y
    return Command(**values), report


def _put(fields: dict, layout, nbits: int = 64) -> bytes:
    word = 0
    for name, first, bits in layout:
        word |= (fields[name] & ((1 << bits) - 1)) << (nbits - first - bits)
    return word.to_bytes(nbits // 8, "big")


def _get(data: bytes, layout, nbits: int = 64) -> dict:
    word = int.from_bytes(bytes(data[: nbits // 8]).ljust(nbits // 8, b"\0"), "big")
    return {name: (word >> (nbits - first - bits)) & ((1 << bits) - 1) for name, first, bits in layout}


def pack_command(vendor: Vendor, cmd: Command) -> bytes:
    """The 8 data bytes of a command already inside the vendor's ranges (see :func:`clamp_command`)."""
    u = {}
    for name, _, bits in COMMAND_LAYOUT:
        lo, hi = vendor.range(name)
        u[name] = to_uint(float(getattr(cmd, name)), lo, hi, bits)
    return _put(u, COMMAND_LAYOUT)


def unpack_command(vendor: Vendor, data: bytes) -> Command:
    """What a motor reads from a command frame (the simulated motors use this)."""
    u = _get(data, COMMAND_LAYOUT)
    return Command(**{name: from_uint(u[name], *vendor.range(name), bits) for name, _, bits in COMMAND_LAYOUT})


def pack_reply(vendor: Vendor, reply: Reply) -> bytes:
    """A reply frame as the motor sends it (values are clamped to the ranges, as the firmware's are)."""
    layout = REPLY_LAYOUTS[vendor.reply]
    u = {}
    for name, _, bits in layout:
        x = getattr(reply, name)
        if name in ("p", "v", "t"):
            lo, hi = vendor.range(name)
            u[name] = to_uint(min(max(float(x), lo), hi), lo, hi, bits)
        elif name in ("t_mos", "t_rotor"):
            u[name] = max(0, min((1 << bits) - 1, int(round(x))))
        else:
            u[name] = int(x)
    return _put(u, layout)


def unpack_reply(vendor: Vendor, data: bytes) -> Reply:
    """Decode a reply frame into SI units."""
    if len(data) < 8:
        raise CanError(f"{vendor.name}: reply of {len(data)} bytes, expected 8")
    layout = REPLY_LAYOUTS[vendor.reply]
    u = _get(data, layout)
    bits = {name: b for name, _, b in layout}
    val = {name: from_uint(u[name], *vendor.range(name), bits[name]) for name in ("p", "v", "t")}
    return Reply(u["id"], val["p"], val["v"], val["t"], float(u.get("t_mos", math.nan)),
                 float(u["t_rotor"]) if "t_rotor" in u else math.nan, u["err"])
