"""One simulated MIT-mode motor: rigid-body joint dynamics under the PD + feed-forward law, heat and error codes.

    J dv/dt = clip(kp (p_des - p) + kd (v_des - v) + t_ff, +-t_avail) - b v - f_c sign(v)

``J`` is the inertia at the output (rotor through the gearbox, plus the link's ``load_inertia``), ``b`` viscous and
``f_c`` Coulomb friction. The motor's torque saturates at its rated peak and falls to zero at the no-load speed, as
a back-EMF-limited drive does. The PD part is integrated implicitly, so gains up to the vendor's kp 500 / kd 5 are
stable at any step. The motor obeys nothing until it is enabled, and leaves motor mode by itself on a fault
(over-temperature, over-current), reporting the vendor's code until it is cleared.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..mit import Command, Reply, pack_reply, unpack_command
from ..vendors import CLEAR, ENTER, EXIT, ZERO, Vendor

STEP = 5e-4            # s; integration step (the drives' own loops run at 10-40 kHz; 2 kHz shows the same motion)
MAX_STEPS = 4000       # per update; past this (a fake clock jumping seconds) the rest is one implicit step
AMBIENT = 25.0         # degC


@dataclass(frozen=True)
class Physical:
    """Unverified, datasheet-order figures at the output shaft."""

    inertia: float          # kg*m^2, rotor reflected through the gearbox
    viscous: float          # N*m*s/rad
    coulomb: float          # N*m
    no_load_speed: float    # rad/s where the available torque reaches zero
    thermal_tau: float = 30.0       # s, winding to ambient
    thermal_rise: float = 90.0      # degC above ambient at sustained peak torque
    temp_limit: float = 100.0       # degC, rotor over-temperature
    overcurrent_time: float = 0.5   # s at saturated torque before the drive trips over-current


PHYSICAL = {
    "damiao-dm4310": Physical(0.0018, 0.02, 0.08, 30.0),
    "damiao-dm4340": Physical(0.012, 0.08, 0.25, 8.0),
    "damiao-dm8009": Physical(0.020, 0.10, 0.40, 45.0),
    "cubemars-ak60-6": Physical(0.0020, 0.02, 0.10, 45.0),
    "cubemars-ak70-10": Physical(0.0050, 0.04, 0.15, 50.0),
    "cubemars-ak80-9": Physical(0.0060, 0.05, 0.15, 50.0),
}


def physical_for(vendor: Vendor) -> Physical:
    """The row's physics, or one scaled from its torque range for a model without figures."""
    return PHYSICAL.get(vendor.name) or Physical(0.0002 * vendor.t_max, 0.002 * vendor.t_max,
                                                 0.01 * vendor.t_max, vendor.v_max)


class SimMotor:
    """A motor with CAN ID ``id``. Its frames go through :meth:`handle`; positions are rad from its own zero."""

    def __init__(self, id: int, vendor: Vendor, clock, physical: Physical | None = None, *,
                 position: float = 0.0, load_inertia: float = 0.0):
        self.id = id
        self.vendor = vendor
        self.clock = clock
        self.phys = physical or physical_for(vendor)
        self.inertia = self.phys.inertia + load_inertia
        self.shaft = position          # rad, absolute
        self.zero = 0.0                # rad, the shaft angle that reads as 0
        self.vel = 0.0
        self.torque = 0.0
        self.t_rotor = self.t_mos = AMBIENT
        self.enabled = False
        self.fault: str | None = None  # a key of vendor.codes
        self.cmd = Command()
        self.external_torque = 0.0     # N*m from outside (gravity, a hand), for tests
        self._saturated_for = 0.0
        self.last = clock()

    @property
    def position(self) -> float:
        return self.shaft - self.zero

    # -- the wire
    def handle(self, data: bytes) -> bytes | None:
        """A frame on this motor's ID; returns the reply's data or None (a disabled motor ignores commands)."""
        now = self.clock()
        self.step(now)
        data = bytes(data)
        if data == ENTER:
            if self.fault is None:
                self.enabled = True
                self.cmd = Command()           # motor mode starts with zero gains: no jump
        elif data == EXIT:
            self.enabled = False
        elif data == ZERO:
            self.zero = self.shaft
        elif data == CLEAR and self.vendor.clear_error:
            self.fault = None
        elif len(data) == 8:
            if not self.enabled:
                # a motor never enabled stays silent; one that tripped keeps telling why (and does not move)
                return self.reply() if self.fault else None
            self.cmd = unpack_command(self.vendor, data)
        else:
            return None
        return self.reply()

    def state_code(self) -> int:
        codes = self.vendor.codes
        if self.fault:
            return codes[self.fault]
        return codes.get("enabled" if self.enabled else "disabled", codes.get("ok", 0))

    def reply(self) -> bytes:
        return pack_reply(self.vendor, Reply(self.id, self.position, self.vel, self.torque, self.t_mos,
                                             self.t_rotor, self.state_code()))

    def trip(self, fault: str) -> None:
        """Raise one of the vendor's error codes (``"over_temp"``, ``"over_current"``, ...): motor mode ends."""
        if fault not in self.vendor.codes:
            raise KeyError(f"{self.vendor.name} has no error {fault!r}; one of {', '.join(self.vendor.codes)}")
        self.fault = fault
        self.enabled = False

    # -- physics
    def step(self, now: float | None = None) -> None:
        now = self.clock() if now is None else now
        dt = now - self.last
        if dt <= 0:
            return
        self.last = now
        n = min(MAX_STEPS, max(1, math.ceil(dt / STEP - 1e-9)))
        h = dt / n
        for _ in range(n):
            self._advance(h)
        self._heat(dt)

    def _advance(self, h: float) -> None:
        ph, J = self.phys, self.inertia
        c = self.cmd if self.enabled else None
        p, v = self.position, self.vel
        avail = self.vendor.t_max * max(0.0, 1.0 - abs(v) / ph.no_load_speed)
        if c is not None:
            demand = c.kp * (c.p - p) + c.kd * (c.v - v) + c.t
            # Against the motion the drive may brake with its full peak; along it back-EMF leaves ``avail``.
            cap = avail if demand * v > 0 else self.vendor.t_max
            saturated = abs(demand) > cap
        else:
            demand, cap, saturated = 0.0, 0.0, False
        ext = self.external_torque
        drive = max(-cap, min(cap, demand))
        if abs(v) < 1e-9 and abs(drive + ext) <= ph.coulomb:     # static friction holds
            self.vel, self.torque = 0.0, drive
            self._saturated_for = self._saturated_for + h if saturated else 0.0
            self._check_current()
            return
        fsign = math.copysign(1.0, v if abs(v) >= 1e-9 else drive + ext)
        if c is not None and not saturated:
            # Backward Euler on the linear PD law: J (v1 - v) = h (kp (p_des - p - h v1) + kd (v_des - v1) + ...)
            rhs = J * v + h * (c.kp * (c.p - p) + c.kd * c.v + c.t + ext - ph.coulomb * fsign)
            v1 = rhs / (J + h * (c.kd + ph.viscous) + h * h * c.kp)
            self.torque = c.kp * (c.p - p - h * v1) + c.kd * (c.v - v1) + c.t
        else:
            v1 = (J * v + h * (drive + ext - ph.coulomb * fsign)) / (J + h * ph.viscous)
            self.torque = drive
        if v != 0.0 and v1 * v < 0 and abs(drive + ext) <= ph.coulomb:
            v1 = 0.0                       # friction stops the joint; it does not push it back
        self.vel = v1
        self.shaft += h * v1
        self._saturated_for = self._saturated_for + h if saturated else 0.0
        self._check_current()

    def _check_current(self) -> None:
        if self.enabled and self._saturated_for >= self.phys.overcurrent_time and "over_current" in self.vendor.codes:
            self.trip("over_current")
            self._saturated_for = 0.0

    def _heat(self, dt: float) -> None:
        ph = self.phys
        load = (self.torque / self.vendor.t_max) ** 2
        k = 1.0 - math.exp(-dt / ph.thermal_tau)
        self.t_rotor += (AMBIENT + ph.thermal_rise * load - self.t_rotor) * k
        self.t_mos += (AMBIENT + 0.5 * ph.thermal_rise * load - self.t_mos) * k
        if self.t_rotor >= ph.temp_limit and self.fault is None:
            self.trip("over_temp")
