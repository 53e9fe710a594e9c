"""A supervised drive of a simulated robot under injected faults, all on one simulated clock, with what the servos
received checked at the servos: the soak test's and ``benchmarks/faults.py``'s common run.

``soak(profile, seconds, faults=..., unplug=(servo id, at s, for s))`` walks the profile's robot on an in-process
simulated bus whose replies are dropped, corrupted and late as ``faults`` says, pulls one servo's cable for a while
(plugging it back is a power cycle: it comes back torque-off), and returns the run with, per servo, every goal it
took and when (its own clock), so goals outside the limits or faster than the slew limit can be counted there.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from robot.hardware import Hardware
from robot.profile import Profile
from robot.twin import simulated_twin, twin_buses

from .drive import AnglesSource, DriveRun, drive
from .gait.robot import RobotGait
from .loop import SimulatedClock


@dataclass
class Soak:
    run: DriveRun
    goals: dict            # actuator name -> (T, 2) array of (servo time s, goal rad)
    outside_limits: int    # goals the servos received outside their joint limits
    over_slew: int         # goals that moved faster than the slew limit, on the servos' clock
    bus_stats: dict


class _Clock(SimulatedClock):
    """The run's clock: sleeping advances it and lets the simulated servos move."""

    def __init__(self, t: float = 100.0):
        super().__init__(t)
        self.bus = None

    def sleep(self, dt: float) -> None:
        super().sleep(dt)
        if self.bus is not None:
            self.bus.step()


def soak(profile: Profile, seconds: float, *, faults: str = "drop=0.01,corrupt=0.01,late=0.01,seed=3",
         unplug: tuple[int, float, float] | None = None, rate_hz: float | None = None) -> Soak:
    hz = float(rate_hz or profile.rate_hz)
    clock = _Clock()
    robot = replace(profile, safety=replace(profile.safety, on_fault="reenable"))
    robot = simulated_twin(robot, clock=clock, faults=faults)
    (bus,) = twin_buses(robot).values()
    clock.bus = bus
    walk = RobotGait(robot).walk(duration=min(seconds, 10.0), rate=hz)
    reps = int(np.ceil(seconds / (len(walk.angles) / hz))) + 1
    angles = np.concatenate([walk.angles, walk.angles[::-1]] * reps)   # back and forth: no jump at a repeat
    state = {"out": False}

    def cable(frame):
        if unplug is None:
            return
        servo, at, length = unplug
        if not state["out"] and at <= frame.t < at + length:
            bus.unplug(servo)
            state["out"] = True
        elif state["out"] is True and frame.t >= at + length:
            bus.plug(servo)                      # a power cycle: back torque-off
            state["out"] = None

    with Hardware(robot, clock=clock) as hw:
        run = drive(hw, AnglesSource(angles, hz), rate_hz=hz, duration=seconds, policy=robot.safety,
                    clock=clock, sleep=clock.sleep, sinks=[cable])
    goals, outside, fast = {}, 0, 0
    tick = 2 * np.pi / 4096
    for a in robot.actuators:
        servo = bus.servo(a.id)
        h = np.array(servo.goal_history, float).reshape(-1, 2)
        rad = (h[:, 1] - 2048) * tick               # uncalibrated: 0 rad at the centre tick
        goals[a.name] = np.stack([h[:, 0], rad], axis=1)
        outside += int(np.sum((rad < a.lower - tick) | (rad > a.upper + tick)))
        # only goals a servo took with torque on move it: a limp (re-powered) servo's goals are not motion
        on = np.array(servo.goal_torque, bool)
        h, rad = h[on], rad[on]
        dt, step = np.diff(h[:, 0]), np.abs(np.diff(rad))
        # the host's allowance (capped at one max_step_time) plus a tick of rounding each side
        fast += int(np.sum(step > a.max_velocity * np.minimum(dt, 0.05) + 2 * tick))
    return Soak(run, goals, outside, fast, dict(bus.stats))
