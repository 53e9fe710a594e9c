import math

import numpy as np
import pytest

from drivers.can.sim.cia402_drive import SimCia402Drive
from robot import LimitError, RobotError
from robot.cia402_group import Cia402Group

from .conftest import ActuatorSpec, BusSpec

CPR = 4096 * 4
NAMES = ["r_shoulder", "r_elbow"]


def actuators():
    return [ActuatorSpec(n, i + 1, "sim-cia402", -1.0, 1.5, 2.0) for i, n in enumerate(NAMES)]


@pytest.fixture
def drives(channel, clock):
    ds = [SimCia402Drive(i, channel=channel, clock=clock, max_velocity=CPR) for i in (1, 2)]
    yield ds
    for d in ds:
        d.close()


def group(channel, clock, safe_state="torque_off", **opts):
    spec = BusSpec("arm", "canopen", {"interface": "virtual", "channel": channel, "counts_per_rev": CPR,
                                      "heartbeat_ms": 0, **opts})
    return Cia402Group(spec, actuators(), safe_state=safe_state, clock=clock)


def rad(d):
    d.step()
    return d.position * 2 * math.pi / CPR


def drive_to(g, clock, goal, steps=100, dt=0.01):
    start = g.read()
    for k in range(1, steps + 1):
        clock.advance(dt)
        g.write(start + (np.asarray(goal) - start) * min(1.0, k / (steps * 0.7)))


def test_drive_to_a_goal_then_torque_off_after_the_block(drives, channel, clock):
    goal = np.array([0.6, -0.4])
    with group(channel, clock) as g:
        assert [r["state"] for r in g.check()] == ["SWITCH ON DISABLED"] * 2
        g.enable()
        assert all(d.state == "OPERATION ENABLED" for d in drives)
        drive_to(g, clock, goal)
        assert g.read() == pytest.approx(goal, abs=2 * math.pi / CPR)
    assert all(d.state == "SWITCH ON DISABLED" for d in drives)
    before = [rad(d) for d in drives]
    clock.advance(1.0)
    assert [rad(d) for d in drives] == pytest.approx(before, abs=1e-12)


def test_safe_state_after_an_exception(drives, channel, clock):
    with pytest.raises(KeyError):
        with group(channel, clock) as g:
            g.enable()
            drive_to(g, clock, [0.2, 0.2], steps=20)
            raise KeyError("boom")
    assert all(d.state == "SWITCH ON DISABLED" for d in drives)


def test_goal_outside_limits_is_refused_and_nothing_is_sent(drives, channel, clock):
    with group(channel, clock) as g:
        g.enable()
        targets = [d.target for d in drives]
        with pytest.raises(LimitError, match="r_shoulder: goal 1.6000 rad is outside"):
            g.write([1.6, 0.0])
        clock.advance(1.0)
        assert [d.target for d in drives] == targets and [rad(d) for d in drives] == pytest.approx([0, 0])


def test_hold_keeps_operation_enabled_at_the_present_pose(drives, channel, clock):
    with group(channel, clock, safe_state="hold") as g:
        g.enable()
        drive_to(g, clock, [0.3, 0.3], steps=30)
    assert all(d.state == "OPERATION ENABLED" for d in drives)
    held = [rad(d) for d in drives]
    clock.advance(1.0)
    assert [rad(d) for d in drives] == pytest.approx(held, abs=1e-9)


def test_a_drive_fault_stops_the_group_and_reset_clears_it(drives, channel, clock):
    import time
    with group(channel, clock) as g:
        g.enable()
        drives[1].trip(0x4310)                  # over-temperature
        deadline = time.monotonic() + 10.0      # bound on the emergency's delivery, not a timing assertion
        with pytest.raises(RobotError, match="node 2: emergency 0x4310"):
            while time.monotonic() < deadline:
                clock.advance(0.01)
                g.write(g.limits.last_goal)
        assert "r_elbow" in g.faults()
        g.disable()
        g.reset_faults()
        assert g.faults() == {}
        g.enable()
        assert all(d.state == "OPERATION ENABLED" for d in drives)


def test_missing_scale_is_a_one_line_error(channel, clock):
    spec = BusSpec("arm", "canopen", {"interface": "virtual", "channel": channel})
    with pytest.raises(RobotError, match="r_shoulder: no counts_per_rev"):
        Cia402Group(spec, actuators(), clock=clock)


def test_simulate_option_starts_the_drives_in_process(channel):
    spec = BusSpec("arm", "canopen", {"interface": "virtual", "channel": channel, "counts_per_rev": CPR,
                                      "simulate": True})
    with Cia402Group(spec, actuators()) as g:
        g.enable()
        sims = g.sims
        assert [d.state for d in sims] == ["OPERATION ENABLED"] * 2
    assert [d.state for d in sims] == ["SWITCH ON DISABLED"] * 2
