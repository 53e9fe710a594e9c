"""Joint limits and slew limits of a group of actuators, on an injected clock.

Every goal that reaches an actuator passes :meth:`Limits.admit`: inside [lower, upper] and no further from the
last goal than ``max_velocity * dt``. ``dt`` is measured on ``clock`` (``time.monotonic`` unless a test or a
simulation hands another), and is capped at ``max_step_time`` so a stalled loop never earns one full-speed jump.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from .errors import RobotError


class LimitError(RobotError):
    """A goal outside a joint's limits or faster than its slew limit; nothing was sent."""


@dataclass
class Limits:
    names: Sequence[str]
    lower: np.ndarray
    upper: np.ndarray
    max_velocity: np.ndarray
    clock: Callable[[], float] = time.monotonic
    max_step_time: float = 0.05     # s
    last_goal: np.ndarray | None = field(default=None, init=False)
    last_time: float = field(default=0.0, init=False)

    def __post_init__(self):
        self.names = list(self.names)
        n = len(self.names)
        self.lower = np.asarray(self.lower, float).reshape(n)
        self.upper = np.asarray(self.upper, float).reshape(n)
        self.max_velocity = np.asarray(self.max_velocity, float).reshape(n)
        for what, v in (("lower limit", self.lower), ("upper limit", self.upper), ("max_velocity", self.max_velocity)):
            bad = np.nonzero(~np.isfinite(v))[0]
            if bad.size:
                raise RobotError(f"{self.names[bad[0]]}: {what} is {v[bad[0]]}, not a finite number")
        bad = np.nonzero(self.lower > self.upper)[0]
        if bad.size:
            k = int(bad[0])
            raise RobotError(f"{self.names[k]}: lower limit {self.lower[k]:.4f} rad is above upper limit "
                             f"{self.upper[k]:.4f} rad")
        bad = np.nonzero(~(self.max_velocity > 0))[0]
        if bad.size:
            raise RobotError(f"{self.names[bad[0]]}: max_velocity must be positive, got {self.max_velocity[bad[0]]}")

    def __len__(self) -> int:
        return len(self.names)

    def check_limits(self, goal) -> np.ndarray:
        """(A,) goal, rad; raises :class:`LimitError` naming the first joint outside its limits."""
        goal = np.asarray(goal, dtype=float).reshape(len(self.names))
        if not np.all(np.isfinite(goal)):
            k = int(np.nonzero(~np.isfinite(goal))[0][0])
            raise LimitError(f"{self.names[k]}: goal is {goal[k]}, not a number of radians; nothing was sent")
        bad = np.nonzero((goal < self.lower - 1e-9) | (goal > self.upper + 1e-9))[0]
        if bad.size:
            k = int(bad[0])
            raise LimitError(f"{self.names[k]}: goal {goal[k]:.4f} rad is outside its limits "
                             f"{self.lower[k]:.4f}..{self.upper[k]:.4f} rad; nothing was sent")
        return goal

    def step_time(self, now: float) -> float:
        return min(max(now - self.last_time, 0.0), self.max_step_time)

    def check_goal(self, goal, now: float | None = None) -> np.ndarray:
        """Raise :class:`LimitError` naming the first joint whose goal breaks its limit or slew limit."""
        goal = self.check_limits(goal)
        if self.last_goal is not None:
            now = self.clock() if now is None else now
            dt = self.step_time(now)
            step = np.abs(goal - self.last_goal)
            fast = np.nonzero(step > self.max_velocity * dt + 1e-6)[0]
            if fast.size:
                k = int(fast[0])
                raise LimitError(f"{self.names[k]}: a step of {step[k]:.4f} rad in {dt * 1e3:.1f} ms exceeds its slew "
                                 f"limit of {self.max_velocity[k]:.3f} rad/s; nothing was sent")
        return goal

    def clamp(self, goal, now: float | None = None) -> np.ndarray:
        """The nearest goal that passes :meth:`check_goal` (limits first, then the slew limit). NaN is refused."""
        goal = np.asarray(goal, dtype=float).reshape(len(self.names))
        if not np.all(np.isfinite(goal)):
            k = int(np.nonzero(~np.isfinite(goal))[0][0])
            raise LimitError(f"{self.names[k]}: goal is {goal[k]}, not a number of radians; nothing was sent")
        goal = np.clip(goal, self.lower, self.upper)
        if self.last_goal is not None:
            now = self.clock() if now is None else now
            d = self.max_velocity * self.step_time(now)
            goal = np.clip(goal, self.last_goal - d, self.last_goal + d)
        return goal

    def admit(self, goal, *, clamp: bool = False, now: float | None = None) -> tuple[np.ndarray, float]:
        """(the goal to send, its time): checked (LimitError) or clamped."""
        now = self.clock() if now is None else now
        return (self.clamp(goal, now) if clamp else self.check_goal(goal, now)), now

    def sent(self, goal, now: float | None) -> None:
        """Record what went out (the reference of the next slew check)."""
        self.last_goal = np.asarray(goal, float).copy()
        self.last_time = self.clock() if now is None else now
