"""The protocol table: one row per wire protocol, in the spirit of python-can's ``BACKENDS``.

A row names its bus class and its simulator engine by module path (``"drivers.dynamixel:Dynamixel2Bus"``), imported
only when a bus of that protocol is opened or simulated, so the table imports nothing and nothing imports in a loop.
Everything else that differs per protocol (its servo family, the model a simulator defaults to, the rates its vendor
SDK opens, the sign of its homing offset, the help a user sees) is data in the row, read where it is needed instead
of branched on. A new vendor is a row and a folder::

    register_protocol("acme", Protocol(bus="acme_vendor.bus:AcmeBus", engine="acme_vendor.engine:AcmeEngine",
                                       family="acme", default_model="acme-a1", sdk_bauds=(1_000_000,),
                                       homing_sign=None, help="Acme A-series"))
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass, replace

from .errors import BusError

# Rates the vendor SDKs open (a family's nominal rate within 3 % of one of these is reached through it).
DYNAMIXEL_SDK_BAUDS = (9600, 19200, 38400, 57600, 115200, 230400, 460800, 500000, 576000, 921600, 1000000, 1152000,
                       2000000, 2500000, 3000000, 3500000, 4000000)
FEETECH_SDK_BAUDS = (4800, 9600, 14400, 19200, 38400, 57600, 115200, 128000, 250000, 500000, 1000000)


@dataclass(frozen=True)
class Protocol:
    """One wire protocol. ``homing_sign`` says how a servo applies Homing_Offset to its reading: +1 adds it
    (Dynamixel X), -1 subtracts it (Feetech STS), None where the servos have no homing register."""
    bus: str                       # "module:Class" of its :class:`drivers.bus.Bus` implementation
    engine: str                    # "module:Class" of its simulator engine (``Engine(sim_bus)``)
    family: str                    # the servo family (:mod:`drivers.models`) whose control table it speaks
    default_model: str             # what a ``sim://`` URL or ``marionette sim`` simulates when no model is named
    sdk_bauds: tuple[int, ...]     # bits/s its vendor SDK can open the port at
    homing_sign: int | None
    help: str                      # one line for a user: the vendor, the protocol, the servos it reaches
    name: str = ""                 # set by :func:`register_protocol`


PROTOCOLS: dict[str, Protocol] = {}


def register_protocol(name: str, row: Protocol) -> Protocol:
    """Add (or replace) the protocol ``name``; returns the row as registered."""
    if row.homing_sign not in (1, -1, None):
        raise BusError(f"protocol {name!r}: homing_sign is +1, -1 or None, got {row.homing_sign!r}")
    row = replace(row, name=name)
    PROTOCOLS[name] = row
    return row


def protocol(name: str) -> Protocol:
    """The row of protocol ``name``; a one-line error lists the known ones."""
    try:
        return PROTOCOLS[name]
    except (KeyError, TypeError):
        raise BusError(f"unknown protocol {name!r}; known: {', '.join(PROTOCOLS)}") from None


def protocol_names() -> tuple[str, ...]:
    return tuple(PROTOCOLS)


def load(path: str):
    """The object a ``"module:attr"`` path names, imported now."""
    module, _, attr = path.partition(":")
    try:
        return getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as e:
        raise BusError(f"cannot load {path!r}: {e}") from None


register_protocol("dynamixel2", Protocol(
    "drivers.dynamixel:Dynamixel2Bus", "drivers.sim.dynamixel2:Dynamixel2Engine", "x", "xl430-w250",
    DYNAMIXEL_SDK_BAUDS, 1, "Dynamixel Protocol 2.0 (X series: XL330, XL430, XM430, XM540)"))
register_protocol("dynamixel1", Protocol(
    "drivers.dynamixel:Dynamixel1Bus", "drivers.sim.dynamixel1:Dynamixel1Engine", "ax", "ax-12a",
    DYNAMIXEL_SDK_BAUDS, None, "Dynamixel Protocol 1.0 (AX-12A)"))
register_protocol("feetech-sts", Protocol(
    "drivers.feetech:FeetechBus", "drivers.sim.feetech:FeetechEngine", "sts", "sts3215",
    FEETECH_SDK_BAUDS, -1, "Feetech STS/SMS, little-endian (STS3215)"))
register_protocol("feetech-scs", Protocol(
    "drivers.feetech:ScsBus", "drivers.sim.feetech:FeetechEngine", "scs", "scs0009",
    FEETECH_SDK_BAUDS, None, "Feetech SCS, big-endian (SCS0009)"))
