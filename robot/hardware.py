"""A profile's hardware: every bus it names, opened, with one actuator group per bus, calibrated from the profile.

:class:`Hardware` is itself an :class:`~robot.actuator.ActuatorGroup` over all of the profile's actuators, in
profile order: ``read()``/``write()`` take (A,) angles in radians and each bus's group checks its share against the
limits. Leaving it leaves every motor in the profile's safe state. The kind of group a bus gets comes from its
protocol (:func:`group_builder`: serial servos or CAN drives); a profile may mix kinds.
"""
from __future__ import annotations

import time
from contextlib import ExitStack
from typing import Callable

import numpy as np

from drivers import open_bus
from drivers.protocols import PROTOCOLS

from .actuator import ActuatorGroup, ActuatorState
from .calibration import read_calibration
from .errors import RobotError
from .limits import Limits
from .profile import CAN_PROTOCOLS, BusSpec, Profile
from .serial_group import Joint, SerialGroup


def serial_group(spec: BusSpec, actuators, cals: dict, profile: Profile, clock,
                 goal_period: float | None = None) -> SerialGroup:
    bus = open_bus(spec.port, spec.protocol, spec.baud)
    bus.supply_v = spec.supply_v        # named in a voltage alarm's message
    joints = [Joint(a.name, a.id, a.lower, a.upper, a.max_velocity, cals.get(a.name), a.model, a.gains)
              for a in actuators]
    try:
        return SerialGroup(bus, joints, profile.safe_state, clock=clock, bus_watchdog=profile.safety.bus_watchdog,
                           goal_period=goal_period)
    except BaseException:
        bus.close()
        raise


def can_group(spec: BusSpec, actuators, cals: dict, profile: Profile, clock,
              goal_period: float | None = None) -> ActuatorGroup:
    from .can_group import can_group as build   # python-can and canopen only for a profile with a CAN bus

    return build(spec, actuators, profile.safe_state, clock)


def group_builder(protocol: str) -> Callable[..., ActuatorGroup] | None:
    """The function that builds ``protocol``'s actuator group: (bus spec, actuators, calibrations, profile, clock,
    goal_period) (the loop's period where the profile smooths its goals, else None; a CAN drive's own
    interpolation is its business)."""
    if protocol in PROTOCOLS:
        return serial_group
    if protocol in CAN_PROTOCOLS:
        return can_group
    return None


class Hardware(ActuatorGroup):
    """Every actuator of a profile, in profile order, across its buses. ``rate_hz``: the control loop's rate (the
    profile's unless given), the period each goal is smoothed over where the profile says ``smooth_goals``."""

    def __init__(self, profile: Profile, calibrated: bool = True, clock: Callable[[], float] = time.monotonic,
                 rate_hz: float | None = None):
        self.profile = profile
        self.safe_state = profile.safe_state
        self.torque_on = False
        cals = read_calibration(profile) if calibrated else {}
        self._stack = ExitStack()
        self.groups: list[tuple[ActuatorGroup, np.ndarray]] = []
        self.notes: list[str] = []       # the buses' advice about their ports (a slow USB latency timer)
        self.names = [a.name for a in profile.actuators]
        period = 1.0 / float(rate_hz or profile.rate_hz) if profile.smooth_goals else None
        try:
            for bname, spec in profile.buses.items():
                acts = [a for a in profile.actuators if a.bus == bname]
                if not acts:
                    continue
                build = group_builder(spec.protocol)
                if build is None:
                    raise RobotError(f"bus {bname!r}: no actuator group speaks {spec.protocol!r} "
                                     f"(known: {', '.join([*PROTOCOLS, *CAN_PROTOCOLS])})", profile.path)
                group = self._stack.enter_context(build(spec, acts, cals, profile, clock, period))
                self.notes += group.notes
                self.groups.append((group, np.array([self.names.index(a.name) for a in acts])))
        except BaseException:
            self._stack.close()
            raise
        self.limits = Limits(self.names, self._gather("lower"), self._gather("upper"),
                             self._gather("max_velocity"), clock=clock)

    def _gather(self, attr: str) -> np.ndarray:
        out = np.zeros(len(self.names))
        for g, idx in self.groups:
            out[idx] = getattr(g, attr)
        return out

    def check(self) -> list[dict]:
        return [row for g, _ in self.groups for row in g.check()]

    def read(self) -> np.ndarray:
        out = np.zeros(len(self.names))
        for g, idx in self.groups:
            out[idx] = g.read()
        return out

    def read_state(self) -> ActuatorState:
        return self._gather_state("read_state")

    def read_effort(self, which: np.ndarray) -> np.ndarray:
        """See :meth:`ActuatorGroup.read_effort`; ``which`` are profile indices, one read per bus they are on."""
        which = np.asarray(which, int)
        out = np.full(len(which), np.nan)
        for g, idx in self.groups:
            here = np.nonzero(np.isin(which, idx))[0]
            if here.size:
                local = np.array([int(np.nonzero(idx == which[k])[0][0]) for k in here])
                out[here] = g.read_effort(local)
        return out

    def read_health(self) -> ActuatorState:
        return self._gather_state("read_health")

    def _gather_state(self, how: str) -> ActuatorState:
        n = len(self.names)
        out = ActuatorState.unknown(n, t=self.limits.clock())
        for g, idx in self.groups:
            s = getattr(g, how)()
            for key in ("position", "velocity", "effort", "temperature", "voltage", "error"):
                getattr(out, key)[idx] = getattr(s, key)
            out.faults.update(s.faults)
        return out

    def faults(self) -> dict[str, str]:
        return {k: v for g, _ in self.groups for k, v in g.faults().items()}

    def enable(self) -> None:
        for g, _ in self.groups:
            g.enable()
        self.torque_on = True
        self.limits.sent(self._gather_goal(), None)

    def _gather_goal(self) -> np.ndarray:
        out = np.zeros(len(self.names))
        for g, idx in self.groups:
            out[idx] = g.limits.last_goal if g.limits.last_goal is not None else np.nan
        return out

    def disable(self) -> None:
        for g, _ in self.groups:
            g.disable()
        self.torque_on = False

    def disable_each(self) -> None:
        for g, _ in self.groups:
            try:
                g.disable_each()
            except Exception:   # every other bus still gets its torque off
                continue
        self.torque_on = False

    def torque_enabled(self) -> np.ndarray:
        out = np.full(len(self.names), np.nan)
        for g, idx in self.groups:
            out[idx] = g.torque_enabled()
        return out

    def watchdog_tripped(self) -> list[str]:
        return [n for g, _ in self.groups if hasattr(g, "watchdog_tripped") for n in g.watchdog_tripped()]

    def reenable(self, names) -> None:
        """Torque back on for ``names`` only, each holding where it is (a group without per-actuator re-enable is
        enabled whole)."""
        for g, idx in self.groups:
            mine = [n for n in names if n in g.names]
            if not mine:
                continue
            if hasattr(g, "reenable"):
                g.reenable(mine)
            else:
                g.enable()
        self.limits.sent(self._gather_goal(), None)
        self.torque_on = True

    def rearm_watchdog(self) -> None:
        for g, _ in self.groups:
            if hasattr(g, "rearm_watchdog"):
                g.rearm_watchdog()

    def write(self, goal, *, clamp: bool = False, now: float | None = None) -> np.ndarray:
        """Send (A,) goals; each bus's group checks (or with ``clamp`` holds) them inside limits and slew limit."""
        goal = np.asarray(goal, float).reshape(len(self.names))
        now = self.limits.clock() if now is None else now
        sent = np.zeros_like(goal)
        for g, idx in self.groups:
            sent[idx] = g.write(goal[idx], clamp=clamp, now=now)
        self.limits.sent(sent, now)
        return sent

    def send(self, goal: np.ndarray) -> None:   # write() hands each group its share; nothing is sent from here
        raise NotImplementedError

    def safe(self) -> None:
        errors = []
        for g, _ in self.groups:
            try:
                g.safe()
            except Exception as e:   # one bus failing must not keep the others from their safe state
                errors.append(e)
        self.torque_on = False
        if errors:
            raise errors[0]

    def safe_verified(self, retries: int = 3) -> list[str]:
        return [n for g, _ in self.groups for n in g.safe_verified(retries)]

    def close(self) -> None:
        self._stack.close()
