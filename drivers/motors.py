"""Many actuators on one bus, in radians, with every goal checked against joint limits and the slew limit.

:class:`MotorGroup` is the layer between a :class:`~drivers.bus.Bus` (register counts) and the rest of the toolkit
(joint angles, rad). It takes plain numbers (drivers import nothing above them); the CLI builds it from a profile.
Used as a context manager it leaves the motors in the profile's safe state on every way out, exceptions and
Ctrl-C included.
"""
from __future__ import annotations

import signal
import threading
import time
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from .bus import Bus
from .calibration import CalibrationTable, JointCalibration
from .errors import BusError
from .models import get_model

# Sign of Homing_Offset in the reading: Dynamixel X adds it (reading = actual + offset), Feetech STS subtracts it.
HOMING_SIGN = {"dynamixel2": 1, "feetech-sts": -1}


class LimitError(BusError):
    """A goal outside a joint's limits or faster than its slew limit; nothing was sent."""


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


def default_calibration(protocol: str, model: str = "") -> JointCalibration:
    """Uncalibrated: 0 rad at the model's centre tick, direction +1, the encoder's whole range."""
    if model:
        m = get_model(model)
        wraps = int(m.ticks_per_rev) if m.ticks_per_rev == int(m.ticks_per_rev) else 0
        return JointCalibration(zero=m.center, range_min=m.min_tick, range_max=m.max_tick,
                                ticks_per_rev=float(m.ticks_per_rev), wraps_at=wraps)
    if protocol in ("dynamixel1", "feetech-scs"):  # 1024 ticks over 300 degrees, no wrap (a dead band instead)
        return JointCalibration(zero=512, range_min=0, range_max=1023, ticks_per_rev=1228.8, wraps_at=0)
    return JointCalibration(zero=2048)


@dataclass
class MotorGroup:
    bus: Bus
    joints: Sequence[Joint]
    safe_state: str = "torque_off"        # torque_off | hold
    max_step_time: float = 0.05           # s; a longer gap between goals earns no bigger step (a stalled loop
                                          # must not turn into one full-speed jump)
    torque_on: bool = field(default=False, init=False)

    def __post_init__(self):
        self.joints = list(self.joints)
        if self.safe_state not in ("torque_off", "hold"):
            raise BusError(f"safe_state must be torque_off or hold, got {self.safe_state!r}")
        self.names = [j.name for j in self.joints]
        self.ids = tuple(int(j.id) for j in self.joints)  # a tuple: the bus checks it once, not every cycle
        if len(set(self.ids)) != len(self.ids):
            raise BusError(f"two actuators share ID {next(i for i in self.ids if self.ids.count(i) > 1)}")
        cals = [j.calibration or default_calibration(self.bus.protocol, j.model) for j in self.joints]
        self.table = CalibrationTable(cals)
        lo, hi = self.table.limits()
        self.lower = np.maximum(np.array([j.lower for j in self.joints], float), lo)
        self.upper = np.minimum(np.array([j.upper for j in self.joints], float), hi)
        empty = np.nonzero(self.lower > self.upper)[0]
        if empty.size:
            j = self.joints[empty[0]]
            raise BusError(f"{j.name}: its limits {j.lower:.3f}..{j.upper:.3f} rad lie outside its calibrated travel "
                           f"{lo[empty[0]]:.3f}..{hi[empty[0]]:.3f} rad; recalibrate or fix the profile")
        self.max_velocity = np.array([j.max_velocity for j in self.joints], float)
        self.last_goal: np.ndarray | None = None
        self.last_time = 0.0

    # -- checks
    def check(self) -> list[dict]:
        """Ping every actuator; raises naming each one that does not answer. Returns the scan rows."""
        rows, missing = [], []
        for j in self.joints:
            n = self.bus.ping(j.id)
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

    # -- torque
    def apply_homing(self) -> list[str]:
        """Write each calibration's Homing_Offset where the servo holds another (e.g. after a swap; torque off)."""
        sign = HOMING_SIGN.get(self.bus.protocol)
        if sign is None:
            return []
        changed = []
        want = np.array([c.homing_offset for c in self.table.cals])
        have = self.bus.sync_read(self.ids, "Homing_Offset")
        for k in np.nonzero(want != have)[0]:
            self.bus.write(self.ids[k], "Torque_Enable", 0)
            self.bus.write(self.ids[k], "Homing_Offset", int(want[k]))
            changed.append(self.names[k])
        return changed

    def enable(self) -> None:
        """Torque on, holding the present pose (the first goal may only move from where the joints are)."""
        self.apply_homing()
        present = self.read()
        self.bus.sync_write(self.ids, "Goal_Position", self.table.to_ticks(present))
        self.bus.torque(self.ids, True)
        self.torque_on = True
        self.last_goal, self.last_time = present, time.monotonic()

    def disable(self) -> None:
        self.bus.torque(self.ids, False)
        self.torque_on = False

    def safe(self) -> None:
        """Leave the motors in the profile's safe state (torque off unless it says hold)."""
        if self.safe_state == "torque_off" and not self.bus.closed:
            self.disable()

    # -- goals
    def check_limits(self, goal) -> np.ndarray:
        """(A,) goal, rad; raises :class:`LimitError` naming the first joint outside its limits."""
        goal = np.asarray(goal, dtype=float).reshape(len(self.joints))
        if not np.all(np.isfinite(goal)):
            k = int(np.nonzero(~np.isfinite(goal))[0][0])
            raise LimitError(f"{self.names[k]}: goal is {goal[k]}, not a number of radians")
        bad = np.nonzero((goal < self.lower - 1e-9) | (goal > self.upper + 1e-9))[0]
        if bad.size:
            k = int(bad[0])
            raise LimitError(f"{self.names[k]}: goal {goal[k]:.4f} rad is outside its limits "
                             f"{self.lower[k]:.4f}..{self.upper[k]:.4f} rad; nothing was sent")
        return goal

    def check_goal(self, goal, now: float | None = None) -> np.ndarray:
        """Raise :class:`LimitError` naming the first joint whose goal breaks its limit or slew limit."""
        goal = self.check_limits(goal)
        if self.last_goal is not None:
            now = time.monotonic() if now is None else now
            dt = min(max(now - self.last_time, 0.0), self.max_step_time)
            step = np.abs(goal - self.last_goal)
            allowed = self.max_velocity * dt + 1e-6
            fast = np.nonzero(step > allowed)[0]
            if fast.size:
                k = int(fast[0])
                raise LimitError(f"{self.names[k]}: a step of {step[k]:.4f} rad in {dt * 1e3:.1f} ms exceeds its slew "
                                 f"limit of {self.max_velocity[k]:.3f} rad/s; nothing was sent")
        return goal

    def clamp(self, goal, now: float | None = None) -> np.ndarray:
        """The nearest goal that passes :meth:`check_goal` (limits first, then the slew limit)."""
        goal = np.clip(np.asarray(goal, dtype=float).reshape(len(self.joints)), self.lower, self.upper)
        if self.last_goal is not None:
            now = time.monotonic() if now is None else now
            dt = min(max(now - self.last_time, 0.0), self.max_step_time)
            d = self.max_velocity * dt
            goal = np.clip(goal, self.last_goal - d, self.last_goal + d)
        return goal

    def write(self, goal, *, clamp: bool = False) -> np.ndarray:
        """Send (A,) goal angles (rad) in one sync write; returns what was sent."""
        if not self.torque_on:
            raise BusError("torque is off: call enable() before sending goals")
        bad = self.faults()
        if bad:
            name, what = next(iter(bad.items()))
            i = self.ids[self.names.index(name)]
            raise BusError(f"{name} (ID {i}) reports {what}: it drops torque until rebooted (power-cycle it, or "
                           "the reboot instruction); nothing was sent")
        now = time.monotonic()
        goal = self.clamp(goal, now) if clamp else self.check_goal(goal, now)
        self.bus.sync_write(self.ids, "Goal_Position", self.table.to_ticks(goal))
        self.last_goal, self.last_time = goal, now
        return goal

    def move_to(self, goal, rate_hz: float = 100.0, tolerance: float = 1e-3) -> np.ndarray:
        """Step toward ``goal`` (rad, inside the limits) at the slew limit, one sync write per tick; blocks."""
        target = self.check_limits(goal)
        period = 1.0 / rate_hz
        while True:
            time.sleep(period)
            sent = self.write(target, clamp=True)
            if np.all(np.abs(sent - target) <= tolerance):
                return sent

    def __enter__(self):
        # `kill` (SIGTERM) would end the process without unwinding this block and leave torque on: turn it into
        # the same path as Ctrl-C while the group is open (main thread only; a handler someone set is kept).
        self._old_term = None
        if threading.current_thread() is threading.main_thread() and \
                signal.getsignal(signal.SIGTERM) in (signal.SIG_DFL, None):
            self._old_term = signal.signal(signal.SIGTERM, _terminate)
        return self

    def __exit__(self, *exc):
        try:
            self.safe()
        finally:
            self.bus.close()
            if self._old_term is not None:
                signal.signal(signal.SIGTERM, self._old_term)
        return False


def _terminate(signum, frame):
    raise KeyboardInterrupt("terminated (SIGTERM)")
