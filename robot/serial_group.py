"""Serial servos (Dynamixel, Feetech) on one bus as an :class:`~robot.actuator.ActuatorGroup`, in radians.

The layer between a :class:`drivers.Bus` (register counts) and the rest of the toolkit (joint angles, rad): every
goal is checked against the joint limits and the slew limit before one sync write carries it, and leaving the group
(exceptions and Ctrl-C included) leaves the motors in the profile's safe state.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from functools import cached_property
from typing import Callable, Sequence

import numpy as np

from drivers import Bus, BusError, NoReply
from drivers.calibration import CalibrationTable, JointCalibration
from drivers.models import get_model
from drivers.protocols import protocol

from .actuator import SAFE_STATES, ActuatorGroup, ActuatorState
from .errors import ActuatorFault, RobotError
from .goal_speed import GoalSpeed, speed_counts
from .limits import Limits
from .profile import GAIN_REGISTERS



def homing_sign(protocol_name: str) -> int | None:
    """Sign of Homing_Offset in the reading (Dynamixel X adds it, Feetech STS subtracts it; None: no such register)."""
    return protocol(protocol_name).homing_sign


@dataclass
class Joint:
    """One actuator: its servo ID and the profile's numbers (rad, rad/s)."""
    name: str
    id: int
    lower: float
    upper: float
    max_velocity: float
    calibration: JointCalibration | None = None
    model: str = ""
    gains: dict | None = None      # the profile's position_p_gain / _d_ / _i_ (register counts), written at enable


def _retried(read, tries: int = 3):
    """``read()``, again on a lost reply (NoReply) up to ``tries`` times: reads are safe to repeat."""
    for attempt in range(tries):
        try:
            return read()
        except NoReply:
            if attempt == tries - 1:
                raise


def default_calibration(protocol_name: str, model: str = "") -> JointCalibration:
    """Uncalibrated: 0 rad at the model's centre tick, direction +1, the encoder's whole range (the protocol's
    default model where the profile names none)."""
    m = get_model(model or protocol(protocol_name).default_model)
    wraps = int(m.ticks_per_rev) if m.ticks_per_rev == int(m.ticks_per_rev) else 0   # a dead band: never wraps
    return JointCalibration(zero=m.center, range_min=m.min_tick, range_max=m.max_tick,
                            ticks_per_rev=float(m.ticks_per_rev), wraps_at=wraps)


class SerialGroup(ActuatorGroup):
    """Servos of one protocol on one :class:`drivers.Bus`, driven in radians.

    ``clock`` times the slew limit (``time.monotonic`` by default; a test or a simulation hands its own).
    ``bus_watchdog`` (s, 0 = off) arms the servos' own watchdog while torque is on, where they have one (Dynamixel
    X: Bus_Watchdog): a process killed mid-run, or a cut cable, then stops the motors within that time.
    ``goal_period`` (s, the control loop's period; None = off) sends each goal with the speed that reaches it in one
    period, in the same sync write (:mod:`robot.goal_speed`), where the family has a speed register beside its goal;
    elsewhere the goal goes alone, with a note.
    """

    def __init__(self, bus: Bus, joints: Sequence[Joint], safe_state: str = "torque_off", *,
                 max_step_time: float = 0.05, clock: Callable[[], float] = time.monotonic,
                 bus_watchdog: float = 0.0, goal_period: float | None = None):
        self.bus = bus
        behaviour = bus.family.behaviour
        # the servos' own watchdog register (None: the family has none, e.g. Feetech) and its unit, s a count
        self._watchdog = behaviour.watchdog_reg if behaviour.watchdog_reg in bus.family.table else None
        self._watchdog_unit = behaviour.watchdog_unit
        if not 0.0 <= bus_watchdog <= 127 * self._watchdog_unit:
            raise RobotError(f"bus_watchdog must be 0 (off) or up to {127 * self._watchdog_unit:g} s, "
                             f"got {bus_watchdog}")
        self.bus_watchdog = bus_watchdog if self._watchdog else 0.0
        self.joints = list(joints)
        if safe_state not in SAFE_STATES:
            raise RobotError(f"safe_state must be one of {', '.join(SAFE_STATES)}, got {safe_state!r}")
        self.safe_state = safe_state
        self.torque_on = False
        self.notes = list(getattr(bus, "notes", []))
        self.names = [j.name for j in self.joints]
        self.ids = tuple(int(j.id) for j in self.joints)  # a tuple: the bus checks it once, not every cycle
        if len(set(self.ids)) != len(self.ids):
            raise RobotError(f"two actuators share ID {next(i for i in self.ids if self.ids.count(i) > 1)}")
        cals = [j.calibration or default_calibration(self.bus.protocol, j.model) for j in self.joints]
        self.table = CalibrationTable(cals)
        lo, hi = self.table.limits()
        lower = np.maximum(np.array([j.lower for j in self.joints], float), lo)
        upper = np.minimum(np.array([j.upper for j in self.joints], float), hi)
        empty = np.nonzero(lower > upper)[0]
        if empty.size:
            j = self.joints[empty[0]]
            raise RobotError(f"{j.name}: its limits {j.lower:.3f}..{j.upper:.3f} rad lie outside its calibrated "
                             f"travel {lo[empty[0]]:.3f}..{hi[empty[0]]:.3f} rad; recalibrate or fix the profile")
        self.limits = Limits(self.names, lower, upper, [j.max_velocity for j in self.joints], clock=clock,
                             max_step_time=max_step_time)
        self.goal_speed = None
        self._now = 0.0       # the time of the goal being sent (write), on the limits' clock
        if goal_period is not None:
            try:
                self.goal_speed = GoalSpeed(bus, [get_model(j.model or protocol(bus.protocol).default_model)
                                                  for j in self.joints], self.limits.max_velocity, goal_period)
            except ValueError as e:
                self.notes.append(f"smooth_goals: {e}; each goal goes alone")

    # the slew reference, as the older MotorGroup named it
    @property
    def last_goal(self) -> np.ndarray | None:
        return self.limits.last_goal

    # -- checks
    def check(self) -> list[dict]:
        """Ping every actuator; raises naming each one that does not answer. Returns the scan rows."""
        rows, missing = [], []
        for j in self.joints:
            n = self._ping(j.id)
            if n is None:
                missing.append(f"{j.name} (ID {j.id})")
            else:
                rows.append({"id": j.id, "model": self.bus.describe(n), "model_number": n, "name": j.name})
                if j.model and rows[-1]["model"] != get_model(j.model).name:
                    raise BusError(f"{j.name} (ID {j.id}) on {self.bus.port} is a {rows[-1]['model']}, but the "
                                   f"profile says {j.model}: fix the profile or put the right servo there")
        if missing and not rows:  # not one servo: the whole bus is off, or at another speed or protocol
            raise BusError(f"no servo answers on {self.bus.port} ({self.bus.protocol}, {self.bus.baud} baud): check "
                           f"the power, the baud rate and the protocol (marionette scan --port {self.bus.port} "
                           f"--protocol {self.bus.protocol} --all-bauds)")
        if missing:
            raise BusError(f"no answer from {', '.join(missing)} on {self.bus.port}: check power and cables, "
                           f"and that each servo has the ID the profile gives it (marionette scan)")
        return rows

    def _ping(self, servo_id: int, tries: int = 3):
        """A ping that gives a lost or garbled reply two more chances: one bad reply on a busy bus is noise, three in
        a row is a finding (then the bus's own message says what it suggests)."""
        for k in range(tries):
            try:
                return self.bus.ping(servo_id)
            except NoReply:
                if k == tries - 1:
                    raise
        return None

    def faults(self) -> dict[str, str]:
        """Actuators whose servo flagged a hardware alarm in its last status packet: name -> what it reports."""
        alarms = self.bus.alarms
        if not alarms:
            return {}
        return {n: self.bus.alarm_text(i, alarms[i]) for n, i in zip(self.names, self.ids) if alarms.get(i)}

    # -- reading
    def read_ticks(self) -> np.ndarray:
        return self.bus.sync_read(self.ids, "Present_Position")

    def read(self) -> np.ndarray:
        """(A,) joint angles, rad."""
        return self.table.to_radians(self.read_ticks())

    def read_state(self) -> ActuatorState:
        """Every Present_* register the servos have, in SI units (one group read each)."""
        return self._state(("position", "velocity", "load", "voltage", "temperature", "error"))

    def read_health(self) -> ActuatorState:
        """Temperatures, voltages and error bits only: three group reads, not six."""
        return self._state(("voltage", "temperature", "error"))

    def read_effort(self, which: np.ndarray) -> np.ndarray:
        """Present_Load (Feetech, XL430: a share of stall torque) or Present_Current (Dynamixel X: A, taken as
        proportional to torque up to the model's stall current and stall torque) of the servos at ``which``, one
        sync read of just those, as N*m in the joints' sign; NaN for a model that reports neither."""
        which = np.asarray(which, int)
        reg = self.bus.family.behaviour.present.get("load")
        out = np.full(len(which), np.nan)
        if len(which) == 0 or reg not in self.bus.family.table:
            return out
        raw = self.bus.sync_read([self.ids[k] for k in which], reg).astype(float)
        return raw * self._effort_per_count[which] * self.table.direction[which]

    @cached_property
    def _effort_per_count(self) -> np.ndarray:
        """(J,) N*m per count of each servo's load register (NaN where its model reports neither load nor current):
        a control loop reads efforts every tick, the models do not change."""
        models = [get_model(j.model or protocol(self.bus.protocol).default_model) for j in self.joints]
        return np.array([m.stall_torque * (m.units["load"] if "load" in m.units else
                                           m.units.get("current", np.nan) / m.stall_current) for m in models])

    def _state(self, what) -> ActuatorState:
        t = self.limits.clock()
        table = self.bus.family.table
        present = self.bus.family.behaviour.present
        state = ActuatorState.unknown(len(self.ids), self.read() if "position" in what else None, t)
        models = [get_model(j.model or protocol(self.bus.protocol).default_model) for j in self.joints]

        def per_servo(quantity, unit):
            raw = self.bus.sync_read(self.ids, present[quantity]).astype(float)
            return raw * np.array([m.units.get(unit, np.nan) for m in models])

        def has(quantity):
            return quantity in what and present.get(quantity) in table

        if has("velocity"):
            state.velocity = per_servo("velocity", "velocity") * self.table.direction
        if has("load") and all("load" in m.units for m in models):
            stall = np.array([m.stall_torque for m in models])
            state.effort = per_servo("load", "load") * stall * self.table.direction
        if has("voltage"):
            state.voltage = per_servo("voltage", "voltage")
        if has("temperature"):
            state.temperature = per_servo("temperature", "temperature")
        if "error" in what and "Hardware_Error_Status" in table:
            state.error = self.bus.sync_read(self.ids, "Hardware_Error_Status").astype(np.int64)
        else:
            state.error = np.array([self.bus.alarms.get(i, 0) for i in self.ids], np.int64)
        state.faults = self.faults()
        return state

    # -- torque
    def apply_homing(self) -> list[str]:
        """Write each calibration's Homing_Offset where the servo holds another (e.g. after a swap; torque off)."""
        if homing_sign(self.bus.protocol) is None:
            return []
        changed = []
        want = np.array([c.homing_offset for c in self.table.cals])
        have = self.bus.sync_read(self.ids, "Homing_Offset")
        for k in np.nonzero(want != have)[0]:
            self.bus.write(self.ids[k], "Torque_Enable", 0)
            self.bus.write(self.ids[k], "Homing_Offset", int(want[k]))
            changed.append(self.names[k])
        rev = self.bus.family.behaviour.reverse_reg
        # the servo's own reverse bit (LeRobot's drive_mode on Dynamixel), which the readings follow; asked only where
        # a calibration sets it, so other profiles send what they always did
        if rev is not None and any(c.drive_mode for c in self.table.cals):
            bits = self.bus.sync_read(self.ids, rev)
            for k, c in enumerate(self.table.cals):
                if int(bits[k]) & 1 != c.drive_mode:
                    self.bus.write(self.ids[k], "Torque_Enable", 0)
                    self.bus.write(self.ids[k], rev, (int(bits[k]) & ~1) | c.drive_mode)
                    if self.names[k] not in changed:
                        changed.append(self.names[k])
        return changed

    def enable(self) -> None:
        """Torque on, holding the present pose (the first goal may only move from where the joints are)."""
        self.apply_homing()
        self.apply_servo_limits()
        self.apply_gains()
        present = _retried(self.read)        # a lost reply on a busy bus must not cost the enable
        self.bus.sync_write(self.ids, "Goal_Position", self.table.to_ticks(present))
        if self.goal_speed is not None:
            self.goal_speed.reset()
        self.bus.torque(self.ids, True)
        self.torque_on = True
        self.limits.sent(present, None)
        self.arm_watchdog()

    def reenable(self, names) -> None:
        """Torque back on for ``names`` only (a servo that was re-powered or cleared), each holding where it is; the
        others carry on. The slew limit then starts from their present pose."""
        ks = [self.names.index(n) for n in names if n in self.names]
        if not ks:
            return
        ids = tuple(self.ids[k] for k in ks)
        for attempt in range(3):     # a lost reply on a busy bus must not cost the servo its re-enable
            try:
                ticks = self.bus.sync_read(ids, "Present_Position")
                break
            except NoReply:
                if attempt == 2:
                    raise
        sub = CalibrationTable([self.table.cals[k] for k in ks])
        present = self.limits.last_goal.copy() if self.limits.last_goal is not None else np.zeros(len(self.ids))
        present[ks] = sub.to_radians(ticks)
        self.bus.sync_write(ids, "Goal_Position", sub.to_ticks(present[ks]))
        if self.goal_speed is not None:
            self.goal_speed.reset()
        self.bus.torque(ids, True)
        if self.bus_watchdog:
            self.bus.sync_write(ids, self._watchdog, max(1, round(self.bus_watchdog / self._watchdog_unit)))
        goal = self.limits.last_goal.copy() if self.limits.last_goal is not None else present.copy()
        goal[ks] = np.clip(present[ks], self.limits.lower[ks], self.limits.upper[ks])
        self.limits.sent(goal, None)
        self.torque_on = True

    def disable(self) -> None:
        self.disarm_watchdog()
        self.bus.torque(self.ids, False)
        self.torque_on = False

    def disable_each(self) -> None:
        for i in self.ids:
            try:
                if self.bus_watchdog:
                    self.bus.write(i, self._watchdog, 0)
                self.bus.write(i, "Torque_Enable", 0)
            except BusError:
                continue   # the next servo still gets its torque off; read-back names this one
        self.torque_on = False

    def torque_enabled(self) -> np.ndarray:
        try:
            v = self.bus.sync_read(self.ids, "Torque_Enable").astype(float)
        except NoReply as e:
            v = np.array([float(e.partial[i]) if i in e.partial else np.nan for i in self.ids])
        except BusError:
            v = np.full(len(self.ids), np.nan)
        return v

    # -- limits held by the servos themselves
    def arm_watchdog(self) -> None:
        """Arm the servos' bus watchdog (Dynamixel X) for ``bus_watchdog`` seconds without an instruction."""
        if self.bus_watchdog:
            self.bus.sync_write(self.ids, self._watchdog, max(1, round(self.bus_watchdog / self._watchdog_unit)))

    def disarm_watchdog(self) -> None:
        """0 to Bus_Watchdog: turns it off and clears a tripped one (the servo refuses goals until then)."""
        if self.bus_watchdog:
            self.bus.sync_write(self.ids, self._watchdog, 0)

    def rearm_watchdog(self) -> None:
        """After the watchdog fired: 0 clears it (goals are accepted again), then it is armed anew."""
        self.disarm_watchdog()
        self.arm_watchdog()

    def watchdog_tripped(self) -> list[str]:
        """Actuators whose bus watchdog fired (the register reads 255 and goal writes are refused)."""
        if not self.bus_watchdog:
            return []
        v = self.bus.sync_read(self.ids, self._watchdog)
        return [n for n, x in zip(self.names, v) if int(x) & 0xFF == 0xFF or int(x) < 0]

    def apply_servo_limits(self) -> list[str]:
        """The profile's limits written into the servos, so they hold them even if the host misbehaves: the slew
        limit as the servo's own velocity limit (Dynamixel Profile_Velocity, Feetech Goal_Velocity), and the joint
        limits as its position limits where the travel does not cross the encoder seam. Torque must be off.
        Returns what was set, for the log."""
        table = self.bus.family.table
        behaviour = self.bus.family.behaviour
        done = []
        models = [get_model(j.model or protocol(self.bus.protocol).default_model) for j in self.joints]
        vel_reg = behaviour.profile_velocity_reg if behaviour.profile_velocity_reg in table else None
        if vel_reg and all("velocity" in m.units for m in models):
            units = np.array([m.units["velocity"] for m in models])
            self.bus.sync_write(self.ids, vel_reg, speed_counts(self.limits.max_velocity, units, table[vel_reg].size))
            done.append(vel_reg)
        lo_reg, hi_reg = behaviour.limit_regs
        if lo_reg in table and hi_reg in table:
            lo = self.table.to_ticks(self.limits.lower)
            hi = self.table.to_ticks(self.limits.upper)
            lo, hi = np.minimum(lo, hi), np.maximum(lo, hi)
            # a travel across the seam (or a reversed one that wraps) cannot be one min..max interval
            # (and limits both 0 would put an AX or SCS servo in wheel mode)
            ok = [not c.crosses_seam and a < b and (not c.wraps_at or (0 <= a < b < c.wraps_at))
                  for c, a, b in zip(self.table.cals, lo, hi)]
            # EEPROM wears: write only where the servo holds other values
            have_lo = self.bus.sync_read(self.ids, lo_reg)
            have_hi = self.bus.sync_read(self.ids, hi_reg)
            ok = [k and (a != x or b != y) for k, a, b, x, y in zip(ok, lo, hi, have_lo, have_hi)]
            ids = [i for i, k in zip(self.ids, ok) if k]
            if ids:
                lo_ok = [int(x) for x, k in zip(lo, ok) if k]
                hi_ok = [int(x) for x, k in zip(hi, ok) if k]
                unlock = "Lock" in table
                if unlock:
                    self.bus.sync_write(ids, "Lock", 0)
                self.bus.sync_write(ids, lo_reg, lo_ok)
                self.bus.sync_write(ids, hi_reg, hi_ok)
                if unlock:
                    self.bus.sync_write(ids, "Lock", 1)
                done.append("position limits")
        return done

    def apply_gains(self) -> list[str]:
        """The profile's position-loop gains written into the servos that state them, then read back: a servo that
        does not hold what was written (a register the firmware clamps, a lost write) stops the enable with a
        RobotError before torque comes on. Dynamixel X gains live in RAM (a power cycle restores the factory
        values), so they are written at every enable. Returns the registers written, for the log."""
        regs = GAIN_REGISTERS.get(self.bus.family.name, {})
        done = []
        for key in ("position_p_gain", "position_d_gain", "position_i_gain"):
            ks = [k for k, j in enumerate(self.joints) if j.gains and key in j.gains]
            if not ks:
                continue
            reg = regs.get(key)
            if reg is None or reg not in self.bus.family.table:
                raise RobotError(f"{self.names[ks[0]]}: {self.bus.family.name} servos have no register for {key}")
            ids = tuple(self.ids[k] for k in ks)
            want = np.array([int(self.joints[k].gains[key]) for k in ks])
            self.bus.sync_write(ids, reg, want)
            have = np.asarray(_retried(lambda: self.bus.sync_read(ids, reg))).astype(np.int64)
            bad = np.nonzero(have != want)[0]
            if bad.size:
                k = ks[bad[0]]
                raise RobotError(f"{self.names[k]} (id {self.ids[k]}): {reg} reads back {int(have[bad[0]])} after "
                                 f"{int(want[bad[0]])} was written ({key} in the profile)")
            done.append(reg)
        return done

    def safe(self) -> None:
        if not self.bus.closed:
            super().safe()

    # -- goals
    def check_limits(self, goal) -> np.ndarray:
        return self.limits.check_limits(goal)

    def check_goal(self, goal, now: float | None = None) -> np.ndarray:
        return self.limits.check_goal(goal, now)

    def clamp(self, goal, now: float | None = None) -> np.ndarray:
        return self.limits.clamp(goal, now)

    def write(self, goal, *, clamp: bool = False, now: float | None = None) -> np.ndarray:
        """Send (A,) goal angles (rad) in one sync write; returns what was sent."""
        if not self.torque_on:
            raise RobotError("torque is off: call enable() before sending goals")
        bad = self.faults()
        if bad:
            name, what = next(iter(bad.items()))
            i = self.ids[self.names.index(name)]
            raise ActuatorFault(f"{name} (ID {i}) reports {what}: it drops torque until rebooted (power-cycle it, "
                                "or the reboot instruction); nothing was sent", list(bad), "alarm")
        self._now = self.limits.clock() if now is None else now     # the goal's time, for its speed (send)
        return super().write(goal, clamp=clamp, now=self._now)

    def send(self, goal: np.ndarray) -> None:
        ticks = self.table.to_ticks(goal)
        last = self.limits.last_goal
        if self.goal_speed is not None and last is not None:
            self.bus.sync_write_bytes(self.ids, *self.goal_speed.block(ticks, goal, last, self._now))
        else:
            self.bus.sync_write(self.ids, "Goal_Position", ticks)

    def move_to(self, goal, rate_hz: float = 100.0, tolerance: float = 1e-3,
                sleep: Callable[[float], None] = time.sleep) -> np.ndarray:
        """Step toward ``goal`` (rad, inside the limits) at the slew limit, one sync write per tick; blocks."""
        target = self.check_limits(goal)
        period = 1.0 / rate_hz
        while True:
            sleep(period)
            sent = self.write(target, clamp=True)
            if np.all(np.abs(sent - target) <= tolerance):
                return sent

    def close(self) -> None:
        self.bus.close()
