"""MIT-mode ("mini cheetah") actuators as data: one row per vendor model, ranges and reply layout.

A row says how the motor maps SI values onto its integer fields (the ranges P, V, T, KP, KD), where each field sits
in the 8-byte reply, which reply IDs it answers on, and what its error codes mean. Adding a motor is adding a row
(:func:`register_vendor`), not a branch. Ranges come from the vendors' manuals and Damiao's reference driver
(DM_CAN.py ``Limit_Param``); a motor flashed with other limits needs its own row or ``ranges`` in the profile.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property

from .errors import CanError

# Field layouts: (name, first bit, bit count), bit 0 = the most significant bit of byte 0 (the wire order).
COMMAND_LAYOUT = (("p", 0, 16), ("v", 16, 12), ("kp", 28, 12), ("kd", 40, 12), ("t", 52, 12))
REPLY_LAYOUTS = {
    # Damiao: b0 = id & 0xF | err << 4, then P16 V12 T12, MOSFET and rotor temperature (degC).
    "damiao": (("err", 0, 4), ("id", 4, 4), ("p", 8, 16), ("v", 24, 12), ("t", 36, 12),
               ("t_mos", 48, 8), ("t_rotor", 56, 8)),
    # CubeMars AK (MIT mode, firmware with temperature and error bytes): b0 = driver id.
    "cubemars": (("id", 0, 8), ("p", 8, 16), ("v", 24, 12), ("t", 36, 12), ("t_mos", 48, 8), ("err", 56, 8)),
}
# Error codes by meaning; the codes in ``ok`` are states, not faults.
DAMIAO_CODES = {"disabled": 0x0, "enabled": 0x1, "over_voltage": 0x8, "under_voltage": 0x9, "over_current": 0xA,
                "mos_over_temp": 0xB, "over_temp": 0xC, "comm_lost": 0xD, "overload": 0xE}
CUBEMARS_CODES = {"ok": 0, "over_temp": 1, "over_current": 2, "over_voltage": 3, "under_voltage": 4,
                  "encoder": 5, "mos_over_temp": 6, "overload": 7}
OK_STATES = ("ok", "disabled", "enabled")

ENTER = bytes([0xFF] * 7 + [0xFC])     # enter motor mode (Damiao: enable)
EXIT = bytes([0xFF] * 7 + [0xFD])      # exit motor mode: torque off
ZERO = bytes([0xFF] * 7 + [0xFE])      # the present position becomes zero
CLEAR = bytes([0xFF] * 7 + [0xFB])     # Damiao: clear a latched error


@dataclass(frozen=True)
class Vendor:
    """One MIT-mode motor model. Ranges are symmetric for P, V, T (``+-p_max`` ...) and start at 0 for KP, KD."""

    name: str
    p_max: float          # rad
    v_max: float          # rad/s
    t_max: float          # N*m
    kp_max: float = 500.0  # N*m/rad
    kd_max: float = 5.0    # N*m*s/rad
    reply: str = "damiao"
    codes: dict = field(default_factory=lambda: dict(DAMIAO_CODES))
    clear_error: bool = True    # understands CLEAR
    #: reply arbitration ID = motor ID + this, unless the bus names one shared master ID
    reply_id_offset: int = 0x80

    def range(self, name: str) -> tuple[float, float]:
        return self._ranges[name]

    @cached_property
    def _ranges(self) -> dict:     # on the hot path of every frame: built once per row
        return {"p": (-self.p_max, self.p_max), "v": (-self.v_max, self.v_max), "t": (-self.t_max, self.t_max),
                "kp": (0.0, self.kp_max), "kd": (0.0, self.kd_max)}

    def describe(self, code: int) -> str:
        for name, c in self.codes.items():
            if c == code:
                return name.replace("_", "-")
        return f"error code {code:#x}"

    def is_fault(self, code: int) -> bool:
        return code not in {self.codes[k] for k in OK_STATES if k in self.codes}

    def with_ranges(self, ranges: dict) -> "Vendor":
        """This row with ranges from a profile (keys p_max, v_max, t_max, kp_max, kd_max)."""
        bad = sorted(set(ranges) - {"p_max", "v_max", "t_max", "kp_max", "kd_max"})
        if bad:
            raise CanError(f"{self.name}: unknown range {bad[0]!r}; ranges are p_max v_max t_max kp_max kd_max")
        return replace(self, **{k: float(v) for k, v in ranges.items()})


def _damiao(model, p, v, t):
    return Vendor(f"damiao-{model}", p, v, t)


def _cubemars(model, p, v, t):
    return Vendor(f"cubemars-{model}", p, v, t, reply="cubemars", codes=dict(CUBEMARS_CODES), clear_error=False)


VENDORS: dict[str, Vendor] = {row.name: row for row in (
    _damiao("dm4310", 12.5, 30.0, 10.0),
    _damiao("dm4310-48v", 12.5, 50.0, 10.0),
    _damiao("dm4340", 12.5, 8.0, 28.0),
    _damiao("dm4340-48v", 12.5, 10.0, 28.0),
    _damiao("dm6006", 12.5, 45.0, 20.0),
    _damiao("dm8006", 12.5, 45.0, 40.0),
    _damiao("dm8009", 12.5, 45.0, 54.0),
    _cubemars("ak60-6", 12.5, 45.0, 15.0),
    _cubemars("ak70-10", 12.5, 50.0, 25.0),
    _cubemars("ak80-6", 12.5, 76.0, 12.0),
    _cubemars("ak80-9", 12.5, 50.0, 18.0),
    _cubemars("ak10-9", 12.5, 50.0, 65.0),
)}


def register_vendor(row: Vendor, *, replace_existing: bool = False) -> Vendor:
    """Add a motor model (e.g. a vendor not listed, or a firmware with other limits)."""
    if row.reply not in REPLY_LAYOUTS:
        raise CanError(f"{row.name}: unknown reply layout {row.reply!r}; one of {', '.join(REPLY_LAYOUTS)}")
    if row.name in VENDORS and not replace_existing:
        raise CanError(f"vendor {row.name!r} is already registered (pass replace_existing=True to change it)")
    if not (row.p_max > 0 and row.v_max > 0 and row.t_max > 0 and row.kp_max > 0 and row.kd_max > 0):
        raise CanError(f"{row.name}: every range must be positive")
    VENDORS[row.name] = row
    return row


def vendor(name: str, ranges: dict | None = None) -> Vendor:
    """The row for ``name`` (e.g. ``"damiao-dm4310"``), with a profile's ``ranges`` applied."""
    row = VENDORS.get(str(name).lower())
    if row is None:
        raise CanError(f"unknown CAN motor {name!r}; known: {', '.join(sorted(VENDORS))} "
                       f"(drivers.can.register_vendor adds one)")
    return row.with_ranges(ranges) if ranges else row
