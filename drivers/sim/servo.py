"""One simulated servo: control-table memory with EEPROM/RAM semantics, and the physics behind the registers.

The memory is a ``bytearray`` laid out exactly as the model's control table; protocol engines read and write bytes
and this class applies what a real servo does on a write (torque enable, goals, ID, limits, lock) and what it does
over time (:meth:`SimServo.step`): position control with a trapezoidal profile (Dynamixel Profile Velocity /
Acceleration, Feetech Goal Speed / Acceleration) or a first-order response when no profile is set; with torque off
the shaft follows :attr:`SimServo.hand` (radians), which is how a script moves a simulated puppet arm. Load comes
from :attr:`SimServo.external_torque` (N·m); sustained load heats the motor; overload and overheating set the
hardware error bits and, where the Shutdown / Unloading mask says so, drop torque as the real servos do.

Internally the shaft angle is kept in raw encoder ticks (float) before homing offset and direction; registers are
integers. Time comes from the injected ``clock`` (seconds), so tests advance a fake clock instead of sleeping.
"""
from __future__ import annotations

import math
import struct

from ..models import Model, decode_signed, encode_signed

CONTROL_PERIOD = 1e-3      # s; real servos run their loop at ~1 kHz, so finer updates would show nothing new
MAX_SUBSTEP = 2e-3         # s; integration step when a long time has passed
FIRST_ORDER_TAU = 0.03     # s; time constant of the response with no motion profile (unverified, looks right)
AMBIENT = 25.0             # degC
THERMAL_TAU = 60.0         # s; winding-to-ambient time constant (unverified)
THERMAL_RISE = 70.0        # degC above ambient at sustained stall torque (unverified; enough to trip 70-80 degC limits)
OVERLOAD_TIME = 1.0        # s of load at or above stall torque before the overload alarm (X-series behaviour)

# Which writes to EEPROM are refused: X series with torque on; AX while Lock is set. Feetech accepts them and keeps
# them across power cycles only while Lock is 0.
EEPROM_RULE = {"x": "torque", "ax": "lock", "sts": "volatile_when_locked", "scs": "volatile_when_locked"}
SHUTDOWN_REG = {"x": "Shutdown", "ax": "Shutdown", "sts": "Unloading_Condition", "scs": "Unloading_Condition"}
TEMP_LIMIT_REG = {"x": "Temperature_Limit", "ax": "Temperature_Limit", "sts": "Max_Temperature_Limit",
                  "scs": "Max_Temperature_Limit"}

# A at stall (unverified: datasheet figures, roughly); the rest assume 1.4 A.
STALL_CURRENT = {"xm430-w350": 2.3, "xm540-w270": 4.4, "xl330-m288": 1.47, "sts3215": 2.7}

OK, ACCESS, RANGE, LIMIT = None, "access", "range", "limit"   # outcomes of a write, mapped to error bytes by engines


class SimServo:
    """A stateful simulated servo of ``model`` answering to ``servo_id``.

    ``clock()`` gives seconds; ``supply()`` gives the bus voltage (V). ``baud`` sets the Baud_Rate register so the
    servo listens at the bus's speed.
    """

    def __init__(self, model: Model, servo_id: int, clock, supply=None, baud: int | None = 1_000_000,
                 on_readdress=None):
        self.model = model
        self.on_readdress = on_readdress or (lambda: None)   # told when ID or baud may have changed
        fam = model.family
        self.family = fam.name
        self.clock = clock
        self.supply = supply or (lambda: model.nominal_voltage)
        self.little = fam.byteorder == "little"
        table = fam.table
        size = max(r.addr + r.size for r in table.values())
        self.size = size
        self.ro = bytearray(size)            # 1 where a byte belongs to a read-only register
        defaults = bytearray(size)
        for name, r in table.items():
            val = model.default(name)
            if name == "Model_Number":
                val = model.model_number
            if name in fam.signed:
                val = encode_signed(val, fam.signed[name], r.size)
            defaults[r.addr:r.addr + r.size] = val.to_bytes(r.size, fam.byteorder)
            if r.access == "R":
                self.ro[r.addr:r.addr + r.size] = b"\x01" * r.size
        self.a = {name: r.addr for name, r in table.items()}
        self._regs = table
        self._goal_addr, self._goal_size = table["Goal_Position"].addr, table["Goal_Position"].size
        self._torque_addr = table["Torque_Enable"].addr
        self._feetech_level = "Response_Status_Level" in table
        self._level_addr = table["Response_Status_Level" if self._feetech_level else "Status_Return_Level"].addr
        defaults[self.a["ID"]] = servo_id
        if baud is not None:
            code = next((c for c, b in fam.baud.items() if b == baud), None)
            if code is not None:
                defaults[self.a["Baud_Rate"]] = code
        self.factory = bytes(defaults)
        self.persisted = bytearray(defaults[:fam.eeprom_end])
        self.mem = bytearray(defaults)
        self.eeprom_end = fam.eeprom_end
        self.eeprom_rule = EEPROM_RULE[fam.name]
        self.shutdown_reg = SHUTDOWN_REG[fam.name]
        self.temp_limit_reg = TEMP_LIMIT_REG[fam.name]
        self.errbits = fam.hw_errors
        self.hand: float | None = None       # rad; where a hand holds the horn while torque is off
        self.external_torque = 0.0           # N·m applied to the horn (gravity, a hand, an obstacle)
        self.temperature = AMBIENT
        self.pending: tuple[int, bytes] | None = None   # reg write waiting for ACTION
        self._ticks_per_rad = model.ticks_per_rev / (2 * math.pi)
        self._vel_unit = model.units["velocity"] * self._ticks_per_rad          # ticks/s per velocity count
        self._current_unit = model.units.get("current", 0.0)
        self._stall_current = STALL_CURRENT.get(model.name, 1.4)
        self._stall_per_volt = model.stall_torque / model.nominal_voltage
        self._clamped = fam.name in ("ax", "scs")   # potentiometer servos: the shaft stops at the ends of travel
        self.shaft = float(model.center)
        self._cfg = self._geo = None
        self.power_on()

    # --- registers ------------------------------------------------------------------------------------------------
    def get(self, name: str) -> int:
        """Register ``name`` as an integer (signed fields decoded)."""
        r = self._regs[name]
        raw = int.from_bytes(self.mem[r.addr:r.addr + r.size], "little" if self.little else "big")
        enc = self.model.family.signed.get(name)
        return decode_signed(raw, enc, r.size) if enc else raw

    def set(self, name: str, value: int) -> None:
        """Set register ``name`` directly (no write semantics, no refusal): for tests poking a servo."""
        self._put(name, value)
        self._cfg = self._geo = None

    def _put(self, name: str, value: int) -> None:
        r = self._regs[name]
        enc = self.model.family.signed.get(name)
        if enc:
            value = encode_signed(int(value), enc, r.size)
        self.mem[r.addr:r.addr + r.size] = (int(value) & ((1 << (8 * r.size)) - 1)).to_bytes(
            r.size, "little" if self.little else "big")

    @property
    def id(self) -> int:
        return self.mem[self.a["ID"]]

    @property
    def torque(self) -> bool:
        return bool(self.mem[self.a["Torque_Enable"]])

    @property
    def hw_error(self) -> int:
        """The servo's current alarm bits (Hardware Error Status on X; the status error byte on AX/Feetech)."""
        return self._alarms

    @property
    def baud(self) -> int | None:
        return self.model.family.baud.get(self.mem[self.a["Baud_Rate"]])

    @property
    def return_delay(self) -> float:
        """Seconds between the end of a request and the start of this servo's reply."""
        return self.mem[self.a["Return_Delay_Time"]] * self.model.family.return_delay_unit

    @property
    def status_level(self) -> int:
        """Normalised to Dynamixel 2.0 meaning: 0 ping only, 1 ping and read, 2 everything."""
        if self._feetech_level:
            return 2 if self.mem[self._level_addr] else 1
        return self.mem[self._level_addr]

    def read(self, addr: int, length: int) -> bytes | None:
        """``length`` bytes from ``addr``, or None when the range leaves the control table."""
        if addr < 0 or length < 0 or addr + length > self.size:
            return None
        return bytes(self.mem[addr:addr + length])

    def write(self, addr: int, data: bytes) -> str | None:
        """Write ``data`` at ``addr`` with the servo's rules; returns OK (None), ACCESS, RANGE or LIMIT."""
        if addr == self._goal_addr and len(data) == self._goal_size:
            return self._write_goal(data)
        end = addr + len(data)
        if addr < 0 or end > self.size or not data:
            return RANGE
        if any(self.ro[addr:end]):
            return ACCESS
        eeprom = addr < self.eeprom_end
        if eeprom and ((self.eeprom_rule == "torque" and self.torque)
                       or (self.eeprom_rule == "lock" and self.get("Lock"))):
            return ACCESS
        a = self.a
        goal = a["Goal_Position"]
        if addr <= goal < end or addr < goal + self._regs["Goal_Position"].size <= end:
            verdict = self._check_goal(addr, data)
            if verdict:
                return verdict
        if addr <= a["Torque_Enable"] < end and data[a["Torque_Enable"] - addr] > 1:
            return RANGE
        if addr <= a["ID"] < end and data[a["ID"] - addr] > 252:
            return RANGE
        if addr <= a["Baud_Rate"] < end and data[a["Baud_Rate"] - addr] not in self.model.family.baud:
            return RANGE
        was_torque = self.torque
        self.mem[addr:end] = data
        if not (addr == goal and end == goal + self._regs["Goal_Position"].size):
            self._cfg = self._geo = None
        if addr <= a["ID"] < end or addr <= a["Baud_Rate"] < end:
            self.on_readdress()
        if eeprom and not (self.eeprom_rule == "volatile_when_locked" and self.get("Lock")):
            self.persisted[addr:min(end, self.eeprom_end)] = data[:self.eeprom_end - addr]
        if addr <= a["Torque_Enable"] < end:
            if self.torque and not was_torque:
                if self._alarms & self._shutdown_mask():
                    self.mem[a["Torque_Enable"]] = 0   # a tripped servo refuses torque until rebooted
                else:
                    self._hold_here()
        if self.torque and addr < goal + self._regs["Goal_Position"].size and end > goal:
            self._retarget()
        return OK

    def _write_goal(self, data: bytes) -> str | None:
        """A whole Goal Position, which every sync write of a control loop sends: checked and applied, nothing else."""
        verdict = self._check_goal(self._goal_addr, data)
        if verdict:
            return verdict
        ga = self._goal_addr
        self.mem[ga:ga + self._goal_size] = data
        if self.mem[self._torque_addr]:
            self.target = self._goal_to_shaft(int.from_bytes(data, self.model.family.byteorder,
                                                             signed=self.family == "x"))
        return OK

    def _check_goal(self, addr: int, data: bytes) -> str | None:
        """X series in position mode and AX refuse a goal outside the position limits (Data Limit / Angle error)."""
        if self.family != "x" and self.family != "ax":
            return None
        r = self._regs["Goal_Position"]
        if addr == r.addr and len(data) == r.size:
            probe = data
        else:
            probe = bytearray(self.mem[r.addr:r.addr + r.size])
            lo, hi = max(addr, r.addr), min(addr + len(data), r.addr + r.size)
            probe[lo - r.addr:hi - r.addr] = data[lo - addr:hi - addr]
        _, _, lo, hi, mode = self._geo or self._geometry()
        if self.family == "x":
            if mode != 3:
                return None
            goal = int.from_bytes(probe, "little", signed=True)
            return LIMIT if not lo <= goal <= hi else None
        goal = int.from_bytes(probe, "little")
        return LIMIT if (lo or hi) and not lo <= goal <= hi else None

    def _geometry(self) -> tuple:
        """(direction, homing offset, lower limit, upper limit, operating mode), decoded once per table change."""
        fam = self.family
        direction = -1.0 if fam == "x" and self.mem[self.a["Drive_Mode"]] & 1 else 1.0
        offset = self.get("Homing_Offset") if "Homing_Offset" in self.a else 0
        if fam == "ax":
            lo, hi = self.get("CW_Angle_Limit"), self.get("CCW_Angle_Limit")
        else:
            lo, hi = self.get("Min_Position_Limit"), self.get("Max_Position_Limit")
        mode = self.mem[self.a["Operating_Mode"]] if "Operating_Mode" in self.a else 0
        self._geo = (direction, offset, lo, hi, mode)
        return self._geo

    # --- power ----------------------------------------------------------------------------------------------------
    def power_on(self) -> None:
        """What a power cycle or reboot does: EEPROM from what was saved, RAM to defaults, alarms cleared."""
        self.mem[:] = self.factory
        self.mem[:self.eeprom_end] = self.persisted
        self._alarms = 0
        self._cfg = self._geo = None
        self.on_readdress()
        self._overload_for = 0.0
        self.pending = None
        self.vel = 0.0
        self.load = 0.0
        span = self.model.max_tick + 1
        if self.family in ("sts", "scs", "x"):
            self.shaft = self.shaft % self.model.ticks_per_rev if self.family != "scs" else self.shaft
        if self.family in ("ax", "scs"):
            self.shaft = min(max(self.shaft, 0.0), span - 1.0)
        self.target = self.shaft
        self.last = self.clock()
        self._present()
        self.set("Goal_Position", max(0, round(self.present_ticks())))   # a powered-up servo's goal is where it is

    def factory_reset(self, keep_id: bool = True, keep_baud: bool = True) -> None:
        sid, baud = self.mem[self.a["ID"]], self.mem[self.a["Baud_Rate"]]
        self.persisted[:] = self.factory[:self.eeprom_end]
        if keep_id:
            self.persisted[self.a["ID"]] = sid
        if keep_baud:
            self.persisted[self.a["Baud_Rate"]] = baud
        self.power_on()

    # --- geometry -------------------------------------------------------------------------------------------------
    def _direction(self) -> float:
        return (self._geo or self._geometry())[0]

    def _offset(self) -> int:
        return (self._geo or self._geometry())[1]

    def present_ticks(self) -> float:
        """Present Position as the servo reports it (homing offset and direction applied), float ticks."""
        c = self.model.center
        if self.family == "x":   # reverse drive mode mirrors about the centre tick, so 0 rad stays 0 rad
            return self._direction() * (self.shaft - c) + c + self._offset()
        if self.family == "sts":
            return (self.shaft - self._offset()) % 4096
        return self.shaft

    def _goal_to_shaft(self, goal: int) -> float:
        direction, offset, lo, hi, _ = self._geo or self._geometry()
        if self.family == "x":
            c = self.model.center
            return direction * (goal - offset - c) + c
        if self.family == "sts":
            if lo or hi:   # both 0 turns limits off (wheel/multi-turn setups)
                goal = min(max(goal, lo), hi)
            return float((goal + offset) % 4096)
        return float(min(max(goal, lo), hi) if (lo or hi) else goal)

    def _retarget(self) -> None:
        self.target = self._goal_to_shaft(self.get("Goal_Position"))

    def _hold_here(self) -> None:
        """Torque just came on: hold where the shaft is (Goal Position := Present Position), as X-series servos do."""
        te = self.a["Torque_Enable"]
        self.mem[te] = 0               # catch up to now as the torque-off servo it was until this write
        self.step(force=True)
        self.mem[te] = 1
        self.hand = None
        self.set("Goal_Position", max(0, round(self.present_ticks())))
        self.target = self.shaft

    def _shutdown_mask(self) -> int:
        return self.mem[self.a[self.shutdown_reg]]

    # --- physics --------------------------------------------------------------------------------------------------
    def _config(self) -> tuple:
        """Settings the physics reads every step, decoded once per change of the control table."""
        m, u = self.model, self.model.units
        if self.family == "x":
            pv, pa = self.get("Profile_Velocity"), self.get("Profile_Acceleration")
        elif self.family == "ax":
            pv, pa = self.get("Moving_Speed") & 0x3FF, 0
        else:
            pv, pa = abs(self.get("Goal_Velocity")), self.mem[self.a["Acceleration"]]
        vprof = pv * u["velocity"] * self._ticks_per_rad if pv else math.inf
        amax = pa * u["acceleration"] * self._ticks_per_rad if pa and "acceleration" in u else math.inf
        uv = u["voltage"]
        self._cfg = (vprof, amax, self.get(self.temp_limit_reg), self.get("Min_Voltage_Limit") * uv,
                     self.get("Max_Voltage_Limit") * uv, m.no_load_speed / m.nominal_voltage * self._ticks_per_rad)
        return self._cfg

    def step(self, now: float | None = None, force: bool = False) -> None:
        """Advance the servo to ``now`` (default: its clock) and refresh the Present registers."""
        now = self.clock() if now is None else now
        dt = now - self.last
        if dt < CONTROL_PERIOD and not force:
            return
        self.last = now
        if dt <= 0:
            return
        vprof, amax, temp_limit, vmin, vmax_lim, speed_per_volt = self._cfg or self._config()
        volts = self.supply()
        start = self.shaft
        errbits = self.errbits
        torque = self.mem[self._torque_addr]
        if torque:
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
        if not vmin <= volts <= vmax_lim:
            self._alarms |= errbits["voltage"]
        elif self.family != "x":
            self._alarms &= ~errbits["voltage"]     # AX/Feetech report the voltage condition while it lasts
        if torque and self._alarms & self._shutdown_mask():
            self.mem[self._torque_addr] = 0
            self.vel = 0.0
        self._present(volts)

    def _wheel(self) -> bool:
        """Velocity control: X Operating Mode 1, Feetech mode 1, AX/SCS with both angle limits 0 (wheel mode)."""
        _, _, lo, hi, mode = self._geo or self._geometry()
        if self.family in ("x", "sts"):
            return mode == 1
        return lo == 0 and hi == 0

    def _spin_goal(self) -> float | None:
        """The commanded shaft speed in ticks/s while in velocity control, else None."""
        if not self._wheel():
            return None
        if self.family == "x":
            raw = self.get("Goal_Velocity")
        elif self.family == "ax":
            raw = self.get("Moving_Speed")
        else:
            raw = self.get("Goal_Velocity")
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
        """Integrate position control over ``dt`` s: trapezoid (finite ``amax``) or first order; ``frac`` is the
        external torque as a fraction of stall, which slows motion against it along the torque-speed line."""
        n = max(1, min(5000, math.ceil(dt / MAX_SUBSTEP)))
        h = dt / n
        target, x, vel = self.target, self.shaft, self.vel
        drag = max(0.0, 1.0 - abs(frac))
        for _ in range(n):
            err = target - x
            if amax == math.inf:
                v = max(-vmax, min(vmax, err / FIRST_ORDER_TAU))
            else:
                vd = math.copysign(min(vmax, math.sqrt(2.0 * amax * abs(err))), err)
                v = vel + max(-amax * h, min(amax * h, vd - vel))
            if v and frac * v < 0:
                v *= drag
            vel = v
            nxt = x + v * h
            if (target - nxt) * err <= 0:      # would pass the goal: arrive instead
                nxt, vel = target, 0.0
            x = nxt
            if vel == 0.0 and x == target:
                break
        self.shaft, self.vel = x, vel

    def _present(self, volts: float | None = None) -> None:
        """Write the Present registers from the physical state."""
        u = self.model.units
        volts = self.supply() if volts is None else volts
        direction = (self._geo or self._geometry())[0]
        pos = round(self.present_ticks())
        vel = round(self.vel * direction / self._vel_unit)
        temp = max(0, min(255, round(self.temperature)))
        volt_units = max(0, min(255, round(volts / u["voltage"])))
        moving = 1 if abs(self.vel) > 0.5 else 0
        if self.family == "x":   # the hot path: X-series addresses are fixed across the family (models.X_SERIES)
            mem = self.mem
            struct.pack_into("<i", mem, 132, pos)
            struct.pack_into("<i", mem, 128, vel)
            if self._current_unit:
                cur = round(self.load * self._stall_current / self._current_unit)
                struct.pack_into("<h", mem, 126, max(-32768, min(32767, cur)))
            else:
                struct.pack_into("<h", mem, 126, max(-1000, min(1000, round(self.load / u["load"]))))
            struct.pack_into("<H", mem, 144, volt_units)
            mem[146] = temp
            mem[122] = moving
            mem[70] = self._alarms
            mem[69] = 1 if self.pending else 0
            return
        put = self._put
        load = max(-1000, min(1000, round(self.load / u["load"])))
        put("Present_Position", max(0, pos))
        put("Present_Speed" if self.family == "ax" else "Present_Velocity", vel)
        put("Present_Load", load)
        if "Present_Current" in self.a:
            put("Present_Current", round(abs(self.load) * self._stall_current / self._current_unit))
        put("Present_Voltage", volt_units)
        put("Present_Temperature", temp)
        put("Moving", moving)
        if "Status" in self.a:
            put("Status", self._alarms)
        if "Registered" in self.a:
            put("Registered", 1 if self.pending else 0)

    # --- helpers for tests and scripts -----------------------------------------------------------------------------
    @property
    def angle(self) -> float:
        """The horn's angle in radians about the model's centre tick (before homing offset and drive mode)."""
        return (self.shaft - self.model.center) / self._ticks_per_rad

    def move_by_hand(self, rad: float) -> None:
        """Hold the horn at ``rad`` (about the centre tick); only moves the shaft while torque is off."""
        self.hand = float(rad)
