"""A hand on the puppet reaches the humanoid within one loop cycle plus the wire time, on the simulators' clock.

Everything runs on one :class:`~retarget.loop.SimulatedClock`: the loop, the supervisor, both actuator groups and
both simulated buses (servo physics and wire). The wire's clock is that same clock, moved on to the next reply
byte's arrival whenever the host looks for bytes, so every wire byte (10 bit times at 1 Mbaud) is paid for on it
as a host waiting for the byte would pay, and nothing else moves it but the loop's sleeps. The measured latency is
therefore set by the pipeline and the wire model only: the same on a fast machine and on a loaded one.
"""
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import drivers.sim as sim
from drivers.sim import SimBus
from retarget.drive import PuppetSource, drive
from retarget.loop import SimulatedClock
from robot.hardware import Hardware
from robot.profile import load_profile

PROFILES = Path(__file__).resolve().parents[2] / "profiles"

PUPPET_ELBOW, HUMANOID_ELBOW = 4, 15        # the l_elbow actuators' IDs in the two profiles
BYTE = 10 / 1_000_000                       # s a byte at 1 Mbaud: start, 8 data, stop bits
#: (loop time s, rad): steps of the puppet's elbow, each held long enough for the humanoid to settle
STEPS = [(0.30, -0.9), (0.60, -0.4), (0.90, -1.2)]


class WireOnClock:
    """A wire clock on the shared simulated clock: asked while a reply is on the way, it first moves the clock to
    the next byte's arrival (the host polls for bytes only when it waits for a reply, so that is when it would
    have the byte); a request's own bytes are carried into the replies behind it by the wire model."""

    def __init__(self, clock: SimulatedClock):
        self.clock, self.wire = clock, None

    def __call__(self) -> float:
        segments = self.wire.segments if self.wire is not None else ()
        if segments and segments[0][1] > self.clock.t:
            self.clock.t = segments[0][1]
        return self.clock.t


class GoalWatch(SimBus):
    """The humanoid's bus, noting when the watched servo's Goal_Position changes: the wire time at which the last
    byte of the packet that changed it reached the servos."""

    def __init__(self, *a, watch: int, **k):
        super().__init__(*a, **k)
        self.watched, self.changes, self.last = self.servo(watch), [], None

    def write(self, data: bytes, at=None) -> int:
        n = super().write(data, at)
        goal = self.watched.get("Goal_Position")
        if goal != self.last:
            self.changes.append((self.wire.free_at, goal))
            self.last = goal
        return n


def simulated_bus(cls, profile, clock, **k):
    """``cls`` (a SimBus) for the profile's one bus, on ``clock``, with wire timing, put behind the profile's URL."""
    (spec,) = profile.buses.values()
    wire = WireOnClock(clock)
    ids = [a.id for a in profile.actuators]
    bus = cls(spec.protocol, profile.actuators[0].model, ids, baud=spec.baud, clock=clock, wire_clock=wire,
              wire_timing=True, **k)
    wire.wire = bus.wire
    for s in bus.servos:
        # the XL430's factory 500 us a reply makes the read-back alone longer than the 10 ms cycle; a tuned robot
        # runs at 0 (the STS3215's default), which also keeps this test to the wire bytes
        s.set("Return_Delay_Time", 0)
    sim.forget(spec.port)
    return sim.register(spec.port, bus)


@pytest.fixture
def profiles():
    puppet, robot = load_profile(PROFILES / "sim_puppet_arm.toml"), load_profile(PROFILES / "sim_humanoid.toml")
    yield puppet, robot
    for p in (puppet, robot):
        for spec in p.buses.values():
            sim.forget(spec.port)


def test_a_step_on_the_puppet_reaches_the_humanoid_within_one_cycle_plus_the_wire_time(profiles):
    puppet, robot = profiles
    clock = SimulatedClock()
    arm_sim = simulated_bus(SimBus, puppet, clock)
    body_sim = simulated_bus(GoalWatch, robot, clock, watch=HUMANOID_ELBOW)
    arm_sim.servo(PUPPET_ELBOW).move_by_hand(-0.6)
    period = 1.0 / robot.rate_hz
    # a puppet reading, then the humanoid's goals: the puppet's sync read (request and 6 replies), the humanoid's
    # sync write of 20 goals (REFERENCE.md section 1; with [robot] smooth_goals each goal's 4 bytes go with its 4 of
    # Profile_Velocity), no return delay
    per_goal = 1 + (8 if robot.smooth_goals else 4)
    wire_time = ((8 + 6) + 8 * 6 + (14 + per_goal * 20)) * BYTE
    moves, now = [], {"t": 0.0}
    pending = list(STEPS)

    def hand(t):                     # PuppetSource calls it with the tick's loop time, before the read
        now["t"] = t

    with Hardware(puppet, clock=clock) as arm, Hardware(robot, clock=clock) as body:
        arm.check()
        arm.disable()

        def read():
            angles = arm.read()
            # the worst case: the hand moves just after a reading, so the next tick's reading is the first to see it
            if pending and now["t"] >= pending[0][0]:
                _, rad = pending.pop(0)
                arm_sim.servo(PUPPET_ELBOW).move_by_hand(rad)
                moves.append(clock())
            return angles

        # The supervisor's poll (temperature, voltage, errors, torque of 20 servos) is ~18 ms of wire at 1 Mbaud and
        # pushes the tick after it late (benchmarks/loop.py's p99); it runs at the start and then not before the
        # steps, so what is measured is the goal's path alone.
        policy = replace(robot.safety, poll_hz=0.1)
        run = drive(body, PuppetSource(read, puppet, robot, hand), rate_hz=robot.rate_hz, duration=1.2,
                    policy=policy, clock=clock, sleep=clock.sleep)
    assert run.stats.overruns == 0 and run.supervisor["safe_state_ok"]
    assert len(moves) == len(STEPS)
    times = np.array([t for t, _ in body_sim.changes])
    for k, t_move in enumerate(moves):
        # the humanoid's elbow goal held still before the step (so the change below is the step's) ...
        before = times[(times > t_move - 0.1) & (times <= t_move)]
        assert before.size == 0, f"step {k}: the elbow goal was still moving before the step"
        # ... and changed within one cycle plus the wire time after it
        latency = times[times > t_move][0] - t_move
        assert latency <= period + wire_time, f"step {k}: {latency * 1e3:.3f} ms"
