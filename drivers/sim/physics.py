"""The physics behind a simulated servo's registers: motion, load, heat, alarms, and the Present registers.

Mixed into :class:`~.servo.SimServo`, which owns the control-table memory; this part reads the decoded settings
(profile, limits, mode) and advances the shaft over time. Position control follows a trapezoidal profile
(Dynamixel Profile Velocity / Acceleration, Feetech Goal Speed / Acceleration) or a first-order response when no
profile is set; velocity control ramps toward the goal speed. An external torque (N·m) slows motion against it along
the torque-speed line, loads the motor, heats it, and past stall for a second trips the overload alarm.
"""
from __future__ import annotations

import math
import struct

from ..values import value_format, value_range

CONTROL_PERIOD = 1e-3      # s; real servos run their loop at ~1 kHz, so finer updates would show nothing new
MAX_SUBSTEP = 2e-3         # s; integration step of the trapezoidal profile when a long time has passed ...
MAX_SUBSTEPS = 200         # ... but no more steps than this per update (long fake-clock jumps stay cheap)
FIRST_ORDER_TAU = 0.03     # s; time constant of the response with no motion profile (unverified, looks right)
AMBIENT = 25.0             # degC
THERMAL_TAU = 60.0         # s; winding-to-ambient time constant (unverified)
THERMAL_RISE = 70.0        # degC above ambient at sustained stall torque (unverified; enough to trip 70-80 degC limits)
OVERLOAD_TIME = 1.0        # s of load at or above stall torque before the overload alarm (X-series behaviour)

#: the quantities a servo shows in its Present registers (a family's ``behaviour.present`` says where), in order
PRESENT = ("position", "velocity", "load", "current", "voltage", "temperature", "moving", "alarms", "registered")


def _encoding_packer(size: int, enc, byteorder: str):
    """``pack_into(mem, addr, value)`` for a register :mod:`struct` cannot pack in one step (sign-magnitude, or a
    two's complement narrower than its bytes), doing what ``SimServo._put`` does (``encode_signed``, then the
    register's bytes) without its lookups: three of a Feetech servo's Present registers are sign-magnitude, and
    they are written every step. None where the register is not 1, 2 or 4 bytes (``_put`` writes it)."""
    code = {1: "B", 2: "H", 4: "I"}.get(size)
    if code is None:
        return None
    put = struct.Struct(("<" if byteorder == "little" else ">") + code).pack_into
    mask = (1 << (8 * size)) - 1
    if enc and enc[0] == "sign":
        bit = 1 << enc[1]
        top = bit - 1

        def pack_sign_magnitude(mem, addr, v):
            if v < 0:
                v = min(-v, top) | bit
            elif v > top:
                v = top
            put(mem, addr, v & mask)
        return pack_sign_magnitude

    def pack_twos(mem, addr, v):
        put(mem, addr, v & mask)
    return pack_twos


class ServoPhysics:
    """Motion, load, temperature and alarms of :class:`~.servo.SimServo` (which provides memory and geometry)."""

    _raw = None   # the physical state the Present registers were last written from (see _present)

    def _config(self) -> tuple:
        """Settings the physics reads every step, decoded once per change of the control table."""
        m, u, b = self.model, self.model.units, self.behaviour
        pv = abs(self.get(b.profile_velocity_reg))   # AX/Feetech: a signed speed register doubles as the cap
        pa = self.get(b.profile_accel_reg) if b.profile_accel_reg else 0
        vprof = pv * u["velocity"] * self._ticks_per_rad if pv else math.inf
        amax = pa * u["acceleration"] * self._ticks_per_rad if pa and "acceleration" in u else math.inf
        uv = u["voltage"]
        self._cfg = (vprof, amax, self.get(self.temp_limit_reg), self.get("Min_Voltage_Limit") * uv,
                     self.get("Max_Voltage_Limit") * uv, m.no_load_speed / m.nominal_voltage * self._ticks_per_rad)
        return self._cfg

    def step(self, now: float | None = None, force: bool = False) -> None:
        """Advance the servo to ``now`` (default: its clock) and refresh the Present registers."""
        now = self.clock() if now is None else now
        due = self._wd_due
        if due is not None and now >= due:
            self._wd_due = None
            if due > self.last:
                self.step(due, force=True)   # move until the moment it fired, then stop there
            self._trip_watchdog(due)
            force = True
        dt = now - self.last
        if dt < CONTROL_PERIOD and not force:
            return
        self.last = now
        if dt <= 0:
            if force:    # no time passed, but the shaft may have been set (by hand, a plant): show where it is
                self._present()
            return
        vprof, amax, temp_limit, vmin, vmax_lim, speed_per_volt = self._cfg or self._config()
        volts = self.supply()
        start = self.shaft
        errbits = self.errbits
        torque = self.mem[self._torque_addr]
        if self.plant is not None:
            self.plant.advance(now)    # shaft, speed and load from the plant, torque from the firmware (.firmware)
        elif torque:
            frac = self.external_torque / (self._stall_per_volt * max(volts, 1e-6))
            vmax = speed_per_volt * max(volts, 0.0)
            spin = self._spin_goal()
            if spin is not None:
                self._spin(dt, max(-vmax, min(vmax, spin)), amax, frac)
            elif start != self.target or self.vel:
                self._move(dt, min(vprof, vmax), amax, frac)
            self.load = max(-2.0, min(2.0, -frac))
            if frac >= 1.0 or frac <= -1.0:
                self._overload_for += dt
                if self._overload_for >= OVERLOAD_TIME:
                    self._alarms |= errbits["overload"]
            else:
                self._overload_for = 0.0
        else:
            if self.hand is not None:
                self.shaft = self.hand * self._ticks_per_rad + self.model.center
            self.vel = (self.shaft - start) / dt
            self.load = 0.0
        if self._clamped:
            if self._wheel():
                self.shaft %= self.model.max_tick + 1
            else:
                self.shaft = min(max(self.shaft, 0.0), float(self.model.max_tick))
        target_temp = AMBIENT + THERMAL_RISE * self.load * self.load
        if abs(target_temp - self.temperature) > 1e-3:
            self.temperature += (target_temp - self.temperature) * (1.0 - math.exp(-dt / THERMAL_TAU))
        if self.temperature >= temp_limit:
            self._alarms |= errbits["overheat"]
        self._check_voltage(volts, vmin, vmax_lim)
        if torque and self._alarms & self._shutdown_mask():
            self.mem[self._torque_addr] = 0
            self.vel = 0.0
        self._present(volts)

    def _check_voltage(self, volts: float, vmin: float, vmax: float) -> None:
        if not vmin <= volts <= vmax:
            self._alarms |= self.errbits["voltage"]
        elif not self._voltage_latches:
            self._alarms &= ~self.errbits["voltage"]     # AX/Feetech report the voltage condition while it lasts

    def check_supply_at_power_on(self) -> None:
        """A servo checks its input voltage as it boots: on the wrong supply it is in alarm before the host's first
        packet, not only after its first control period (a host that pings and reads within a millisecond of power-on
        must see the alarm)."""
        cfg = self._cfg or self._config()
        self._check_voltage(self.supply(), cfg[3], cfg[4])
        self._present()

    def _wheel(self) -> bool:
        """Velocity control: X Operating Mode 1, Feetech mode 1, AX/SCS with both angle limits 0 (wheel mode)."""
        _, _, lo, hi, mode = self._geo or self._geometry()
        vm = self.behaviour.velocity_mode
        if vm is not None:
            return mode == vm
        return lo == 0 and hi == 0

    def _spin_goal(self) -> float | None:
        """The commanded shaft speed in ticks/s while in velocity control, else None."""
        if not self._wheel():
            return None
        raw = self.get(self.behaviour.goal_velocity_reg)
        return raw * self._vel_unit * (self._geo or self._geometry())[0]

    def _spin(self, dt: float, goal: float, amax: float, frac: float) -> None:
        """Velocity control over ``dt`` s: the speed ramps toward ``goal`` (ticks/s) at ``amax``, slowed by load."""
        if goal and frac * goal < 0:
            goal *= max(0.0, 1.0 - abs(frac))
        v0 = self.vel
        if amax == math.inf:
            self.shaft += goal * dt
            self.vel = goal
            return
        ramp = min(dt, abs(goal - v0) / amax)          # exact: ramp at amax, then cruise
        a = math.copysign(amax, goal - v0)
        self.shaft += v0 * ramp + 0.5 * a * ramp * ramp + goal * (dt - ramp) if ramp < dt else \
            v0 * dt + 0.5 * a * dt * dt
        self.vel = goal if ramp < dt else v0 + a * dt

    def _move(self, dt: float, vmax: float, amax: float, frac: float) -> None:
        """Position control over ``dt`` s: first order (no acceleration limit) or trapezoid; ``frac`` is the
        external torque as a fraction of stall, which slows motion against it along the torque-speed line."""
        target, x = self.target, self.shaft
        err = target - x
        drag = max(0.0, 1.0 - abs(frac)) if frac * err < 0 else 1.0
        if amax == math.inf:
            self._first_order(dt, vmax * drag, drag)
            return
        # Trapezoid: integrate, but never more than MAX_SUBSTEPS steps, so a test that jumps its clock by
        # seconds costs milliseconds (a real control loop steps every ~1 ms and takes one step).
        n = max(1, min(MAX_SUBSTEPS, math.ceil(dt / MAX_SUBSTEP)))
        h = dt / n
        vel = self.vel
        for _ in range(n):
            err = target - x
            vd = math.copysign(min(vmax, math.sqrt(2.0 * amax * abs(err))), err)
            v = (vel + max(-amax * h, min(amax * h, vd - vel))) * drag
            vel = v
            nxt = x + v * h
            if (target - nxt) * err <= 0:      # would pass the goal: arrive instead
                nxt, vel = target, 0.0
            x = nxt
            if vel == 0.0 and x == target:
                break
        self.shaft, self.vel = x, vel

    def _first_order(self, dt: float, vmax: float, drag: float) -> None:
        """Exact solution of v = clip((goal - x) / tau, +-vmax): a cruise at vmax, then an exponential approach."""
        tau = FIRST_ORDER_TAU / drag if drag > 0 else math.inf
        err = self.target - self.shaft
        sign = 1.0 if err > 0 else -1.0
        left = dt
        if vmax <= 0 or tau == math.inf:
            self.vel = 0.0
            return
        if abs(err) > vmax * tau:                  # saturated: cruise until within vmax * tau of the goal
            t_sat = (abs(err) - vmax * tau) / vmax
            if t_sat >= left:
                self.shaft += sign * vmax * left
                self.vel = sign * vmax
                return
            self.shaft += sign * (abs(err) - vmax * tau)
            left -= t_sat
            err = self.target - self.shaft
        err *= math.exp(-left / tau)
        if abs(err) < 1e-3:                        # well inside a tick: arrived
            self.shaft, self.vel = self.target, 0.0
        else:
            self.shaft, self.vel = self.target - err, err / tau

    def _plan_present(self) -> None:
        """Where each Present quantity goes (the family's ``behaviour.present``), worked out once: its address, the
        struct code that packs it in one step (None: sign-magnitude, written through the table), and the range the
        register holds, which a shown value is clamped to."""
        fam, u = self.model.family, self.model.units
        self._voltage_latches = fam.behaviour.voltage_alarm_latches
        self._shows_load = "load" in u
        plan = []
        for quantity, name in fam.behaviour.present.items():
            r = fam.table.get(name)
            if r is None or (quantity == "load" and not self._shows_load) or (quantity == "current" and
                                                                                 not self._current_unit):
                continue   # this family or model does not show it (XL430 shows load where XM430 shows current)
            enc = fam.signed.get(name)
            fmt = value_format(r.size, enc, fam.byteorder)
            plan.append((PRESENT.index(quantity), name, r.addr,
                         struct.Struct(fmt).pack_into if fmt else _encoding_packer(r.size, enc, fam.byteorder),
                         *value_range(r.size, enc)))
        self._present_plan = tuple(plan)

    def _present(self, volts: float | None = None) -> None:
        """Write the Present registers from the physical state."""
        u = self.model.units
        volts = self.supply() if volts is None else volts
        geo = self._geo or self._geometry()
        # Everything the registers below are computed from: when none of it changed since they were written (a
        # servo at rest, or one whose step changed nothing), neither did they.
        raw = (self.shaft, self.vel, self.temperature, volts, self.load, self._alarms, self.pending is not None, geo)
        if raw == self._raw and self._shown is not None:
            return
        self._raw = raw
        direction = geo[0]
        pos = round(self.present_ticks())
        vel = round(self.vel * direction / self._vel_unit)
        temp = max(0, min(255, round(self.temperature)))
        volt_units = max(0, min(255, round(volts / u["voltage"])))
        moving = 1 if abs(self.vel) > 0.5 else 0
        # A servo at rest shows the same numbers step after step: leave its memory alone then. (Anything else that
        # writes these registers, power-up or a test's set(), forgets what was shown.)
        shown = (pos, vel, temp, volt_units, moving, self.load, self._alarms, self.pending is not None)
        if shown == self._shown:
            return
        self._shown = shown
        load = max(-1000, min(1000, round(self.load / u["load"]))) if self._shows_load else 0
        cur = 0
        if self._current_unit:
            cur = round(self.load * self._stall_current / self._current_unit)
            if not self.behaviour.signed_current:
                cur = abs(cur)
        values = (pos, vel, load, cur, volt_units, temp, moving, self._alarms, 1 if self.pending else 0)  # PRESENT
        mem = self.mem
        for k, name, addr, pack_into, lo, hi in self._present_plan:
            v = values[k]
            if v < lo:
                v = lo
            elif v > hi:
                v = hi
            if pack_into is None:
                self._put(name, v)
            else:
                pack_into(mem, addr, v)
