"""The profile's ``[safety]`` table: what the supervisor does about stale input, faults and hot or starved servos.

    [safety]
    input_timeout = 0.1      # s without a fresh goal from the source: hold the last one
    hold_timeout = 1.0       # s of holding: the safe state, and the run stops
    transient_cycles = 5     # consecutive cycles a bus error may be held over before the run stops
    on_fault = "stop"        # a servo found torque-off (re-powered) or in alarm: "stop" | "reenable"
    poll_hz = 2.0            # temperature, voltage, error and torque polling
    derate_temperature = 60  # degC: from here the slew limit shrinks ...
    stop_temperature = 70    # ... to nothing here, where the run stops
    min_voltage = 0          # V: a supply under this (or over max_voltage) stops the run; 0 = not checked
    max_voltage = 0
    ramp_speed = 0.5         # share of each actuator's max_velocity for the ramp-in from the present pose
    ramp_timeout = 10.0      # s the ramp-in may take before the run is refused
    bus_watchdog = 0.2       # s: the servos' own watchdog while torque is on (Dynamixel X); 0 = off

Every value is checked (finite, in range) when the profile loads, before anything is opened.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

from .errors import RobotError
from .tomlfile import line_of

FAULT_POLICIES = ("stop", "reenable")


@dataclass(frozen=True)
class SafetyPolicy:
    input_timeout: float = 0.1
    hold_timeout: float = 1.0
    transient_cycles: int = 5
    on_fault: str = "stop"
    poll_hz: float = 2.0
    derate_temperature: float = 60.0
    stop_temperature: float = 70.0
    min_voltage: float = 0.0
    max_voltage: float = 0.0
    ramp_speed: float = 0.5
    ramp_timeout: float = 10.0
    bus_watchdog: float = 0.2


#: (low, high, low is open) of every number
_RANGES = {"input_timeout": (0.0, 60.0, True), "hold_timeout": (0.0, 600.0, True), "transient_cycles": (0, 1000, False),
           "poll_hz": (0.0, 100.0, True), "derate_temperature": (0.0, 150.0, False),
           "stop_temperature": (0.0, 150.0, True), "min_voltage": (0.0, 100.0, False),
           "max_voltage": (0.0, 100.0, False), "ramp_speed": (0.0, 1.0, True), "ramp_timeout": (0.0, 600.0, True),
           "bus_watchdog": (0.0, 2.54, False)}


def safety_policy(table: dict, path=None, text: str = "") -> SafetyPolicy:
    """A profile's ``[safety]`` table over the defaults; a bad value is a RobotError naming file and line."""
    known = {f.name: f for f in fields(SafetyPolicy)}

    def fail(msg, key=None):
        raise RobotError(msg, path, line_of(text, "safety", key))

    kw = {}
    for key, v in table.items():
        if key not in known:
            fail(f"safety: unknown key {key!r} (known: {', '.join(known)})", key)
        if key == "on_fault":
            if v not in FAULT_POLICIES:
                fail(f"safety.on_fault must be one of {', '.join(FAULT_POLICIES)}, got {v!r}", key)
            kw[key] = v
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            fail(f"safety.{key} must be a finite number, got {v!r}", key)
        lo, hi, open_lo = _RANGES[key]
        if (v <= lo if open_lo else v < lo) or v > hi:
            fail(f"safety.{key} = {v!r} is out of range ({'above' if open_lo else 'from'} {lo:g} to {hi:g})", key)
        if key == "transient_cycles" and v != int(v):
            fail(f"safety.transient_cycles must be a whole number, got {v!r}", key)
        kw[key] = int(v) if key == "transient_cycles" else float(v)
    policy = SafetyPolicy(**kw)
    if policy.hold_timeout < policy.input_timeout:
        fail("safety.hold_timeout must not be shorter than safety.input_timeout", "hold_timeout")
    if policy.stop_temperature <= policy.derate_temperature:
        fail("safety.stop_temperature must be above safety.derate_temperature", "stop_temperature")
    if policy.max_voltage and policy.max_voltage <= policy.min_voltage:
        fail("safety.max_voltage must be above safety.min_voltage", "max_voltage")
    return policy
