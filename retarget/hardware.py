"""A profile's actuators as motor groups: one :class:`drivers.motors.MotorGroup` per bus, calibrated from the profile.

This is where the body (rig.profile) meets the wire (drivers): the only place that knows both, below the CLI.
"""
from __future__ import annotations

from contextlib import ExitStack

import numpy as np

from drivers.bus import open_bus
from drivers.calibration import read_calibration
from drivers.motors import Joint, MotorGroup
from rig.profile import Profile


class Motors:
    """Every actuator of a profile, in profile order, across its buses; a context manager that leaves every motor in
    the profile's safe state on any way out. ``read()``/``write()`` take (A,) angles in radians."""

    def __init__(self, profile: Profile, calibrated: bool = True):
        self.profile = profile
        cals = read_calibration(profile.path) if (calibrated and profile.path is not None) else {}
        self._stack = ExitStack()
        self.groups: list[tuple[MotorGroup, np.ndarray]] = []
        self.notes: list[str] = []       # the buses' advice about their ports (a slow USB latency timer)
        names = [a.name for a in profile.actuators]
        try:
            for bname, spec in profile.buses.items():
                acts = [a for a in profile.actuators if a.bus == bname]
                if not acts:
                    continue
                bus = open_bus(spec.port, spec.protocol, spec.baud)
                self.notes += bus.notes
                joints = [Joint(a.name, a.id, a.lower, a.upper, a.max_velocity, cals.get(a.name), a.model)
                          for a in acts]
                group = self._stack.enter_context(MotorGroup(bus, joints, profile.safe_state))
                self.groups.append((group, np.array([names.index(a.name) for a in acts])))
        except BaseException:
            self._stack.close()
            raise

    def check(self) -> list[dict]:
        return [row for g, _ in self.groups for row in g.check()]

    def read(self) -> np.ndarray:
        out = np.zeros(len(self.profile.actuators))
        for g, idx in self.groups:
            out[idx] = g.read()
        return out

    def enable(self) -> None:
        for g, _ in self.groups:
            g.enable()

    def disable(self) -> None:
        for g, _ in self.groups:
            g.disable()

    def write(self, goal, clamp: bool = False) -> np.ndarray:
        """Send (A,) goals; each bus's group checks (or with ``clamp`` holds) them inside limits and slew limit."""
        goal = np.asarray(goal, float)
        sent = np.zeros_like(goal)
        for g, idx in self.groups:
            sent[idx] = g.write(goal[idx], clamp=clamp)
        return sent

    def _gather(self, attr: str) -> np.ndarray:
        out = np.zeros(len(self.profile.actuators))
        for g, idx in self.groups:
            out[idx] = getattr(g, attr)
        return out

    @property
    def lower(self) -> np.ndarray:
        """(A,) the limits each group enforces (the profile's, narrowed to the calibrated travel), rad."""
        return self._gather("lower")

    @property
    def upper(self) -> np.ndarray:
        return self._gather("upper")

    def close(self) -> None:
        self._stack.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
