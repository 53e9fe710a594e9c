"""Each goal sent with the speed that reaches it in one loop period, in the same sync write as the goal.

A control loop hands a position servo a new goal every period (10 ms at 100 Hz). With no motion profile the servo's
desired position steps to it at the start of the period; with the profile capped at the joint's slew limit (as
:meth:`robot.serial_group.SerialGroup.apply_servo_limits` sets it) the desired position runs there at that cap and
stops. Either way the position loop's terms jump at every tick, and with a derivative gain (the shipped humanoid's
D 4000) every moving servo's motor is kicked for the first milliseconds of each period, then braked: a 100 Hz
torque ripple. In the physics twin that ripple carried the walking robot's centre of pressure to within 2-3 mm of
its soles' edges for a millisecond after every tick, standing on one foot, on every walk (benchmarks/RESULTS.md,
session 8).

Sent with the speed that gets there in one period (Dynamixel X Profile_Velocity, Feetech STS/SCS Goal_Velocity,
AX Moving_Speed), the servo's own profile moves the desired position through the period at the walk's
speed instead: the position loop sees a ramp, not a step. Feetech's own SDK writes a goal this way (WritePosEx:
position, time, speed in one packet). The speed is capped at the joint's slew limit, so the servo-side velocity
limit holds as before, and is at least one count (0 means "no limit" to these servos).

Costs the speed register's bytes on every goal write (4 per servo on Dynamixel X: 80 more bytes a tick on the
20-servo humanoid's bus). The profile switches it: ``[robot] smooth_goals = true``.
"""
from __future__ import annotations

import numpy as np

from drivers.values import encode

GOAL = "Goal_Position"
FILL = ("Goal_Time",)     # a register between the goal and its speed that is written 0 (Feetech: "no time")
HEADROOM = 1.05           # the speed sent is this much above the period's: the move ends just inside the period


def speed_counts(max_velocity, unit, size: int) -> np.ndarray:
    """(N,) speed-register counts of ``max_velocity`` (rad/s) at ``unit`` rad/s a count, rounded down, at least 1
    (0 means "no limit" to these servos) and within a register of ``size`` bytes, signed or sign-magnitude."""
    top = (1 << (8 * min(size, 2) - 1)) - 1
    return np.clip(np.floor(np.asarray(max_velocity, float) / np.asarray(unit, float)), 1, top).astype(np.int64)


class GoalSpeed:
    """The goal-and-speed block of a group of servos on one bus: :meth:`block` gives the address and the (N, span)
    bytes of one sync write. Raises ValueError where the family has no speed register next to its goal, or a
    servo's velocity unit is unknown."""

    def __init__(self, bus, models, max_velocity, period: float):
        if not period > 0:
            raise ValueError(f"the loop period must be positive, got {period}")
        family = bus.family
        table = family.table
        speed = family.behaviour.profile_velocity_reg
        if GOAL not in table or speed not in table:
            raise ValueError(f"{family.name}: no {GOAL} and {speed} registers")
        regs = sorted([(table[GOAL].addr, GOAL), (table[speed].addr, speed)])
        start = regs[0][0]
        end = max(table[n].addr + table[n].size for _, n in regs)
        covered = {n for _, n in regs}
        inside = sorted((r.addr, n) for n, r in table.items() if start <= r.addr < end and n not in covered)
        bad = [n for _, n in inside if n not in FILL]
        if bad:
            raise ValueError(f"{family.name}: {', '.join(bad)} lies between {GOAL} and {speed}")
        parts = sorted([*regs, *inside])
        at = start
        for addr, n in parts:
            if addr != at:
                raise ValueError(f"{family.name}: a gap at address {at} between {GOAL} and {speed}")
            at = addr + table[n].size
        units = []
        for m in models:
            if "velocity" not in m.units:
                raise ValueError(f"{m.name}: no velocity unit")
            units.append(m.units["velocity"])
        self.bus = bus
        self.speed_reg = speed
        self.addr, self.span = start, end - start
        self.parts = [(n, table[n].addr - start, table[n].size) for _, n in parts]
        self.unit = np.asarray(units, float)                  # rad/s per count
        self.period = float(period)
        self.cap = speed_counts(max_velocity, self.unit, table[speed].size)
        self._desired = self._target = self._speed = None     # where the servos' profiles are heading (rad, rad/s)
        self._t = 0.0

    def reset(self) -> None:
        """Forget where the servos' profiles are (torque came on, holding the present pose)."""
        self._desired = None

    def counts(self, step) -> np.ndarray:
        """(N,) speed counts that cover ``step`` (rad, per servo) in one period, within 1..the slew limit's."""
        want = np.abs(np.asarray(step, float)) / self.period * HEADROOM / self.unit
        return np.clip(np.ceil(want), 1, self.cap).astype(np.int64)

    def block(self, ticks, goal, last, now: float) -> tuple[int, np.ndarray]:
        """(address, (N, span) uint8): the goals ``ticks`` (``goal`` in rad, sent at ``now`` s; ``last``: the goal
        before it) with the speed that takes each servo's profile there in one period, from where that profile has
        got to: the last goal when the loop keeps its period, short of it when a goal comes early (then the speed
        closes the gap too)."""
        goal = np.asarray(goal, float)
        if self._desired is None:
            desired = np.asarray(last, float)
        else:
            reach = self._speed * max(0.0, now - self._t)
            desired = self._desired + np.clip(self._target - self._desired, -reach, reach)
        counts = self.counts(goal - desired)
        if self._target is not None:
            # a goal that stays put goes with the slew cap: where the profile is there already nothing moves, and
            # where it is not (a goal lost on the wire, a clock that ran ahead) the servo gets there as it would
            # unsmoothed, not at one count
            still = goal == self._target
            counts[still] = self.cap[still]
        self._desired, self._target, self._speed, self._t = desired, goal.copy(), counts * self.unit, now
        values = {GOAL: np.asarray(ticks), self.speed_reg: counts}
        n = len(values[GOAL])
        out = np.zeros((n, self.span), np.uint8)
        order = self.bus.family.byteorder
        for name, off, size in self.parts:
            if name in values:
                out[:, off:off + size] = encode(values[name], size, self.bus.family.signed.get(name), order, name)
        return self.addr, out


__all__ = ["GoalSpeed", "HEADROOM", "speed_counts"]
