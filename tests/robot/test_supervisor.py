"""The supervisor on simulated servos, all on one fake clock: start gate and ramp-in, stale input held then stopped,
bus errors held over, a re-powered or alarmed servo stopped or re-enabled, hot servos derated then stopped, and the
exit path confirmed servo by servo."""
import math

import numpy as np
import pytest

from drivers import open_bus
from drivers.sim import SimBus, forget, register
from robot import RobotError
from robot.errors import SupervisorStop
from robot.safety import SafetyPolicy
from robot.serial_group import Joint, SerialGroup
from robot.supervisor import Supervisor


class Clock:
    """One clock for the servos' physics, the group's slew limit and the supervisor's timeouts."""

    def __init__(self):
        self.t = 10.0
        self.sim = None

    def __call__(self):
        return self.t

    def sleep(self, dt):
        self.t += dt
        if self.sim is not None:
            self.sim.step()


@pytest.fixture
def rig(request):
    made = []

    def make(policy=SafetyPolicy(), faults=None, bus_watchdog=0.0):
        clock = Clock()
        url = f"sim://dynamixel2?model=xl430-w250&ids=1-3&name={request.node.name}"
        sim = register(url, SimBus("dynamixel2", "xl430-w250", "1-3", clock=clock, faults=faults))
        clock.sim = sim
        joints = [Joint("hip", 1, -1.0, 1.0, 2.0, model="xl430-w250"), Joint("knee", 2, 0.0, 2.0, 2.0,
                                                                            model="xl430-w250"),
                  Joint("ankle", 3, -0.8, 0.8, 2.0, model="xl430-w250")]
        group = SerialGroup(open_bus(url, "dynamixel2"), joints, clock=clock, bus_watchdog=bus_watchdog)
        made.append((url, group))
        return sim, group, Supervisor(group, policy, clock=clock, sleep=clock.sleep), clock

    yield make
    for url, group in made:
        group.close()
        forget(url)


def torques(sim):
    return [sim.servo(i).torque for i in (1, 2, 3)]


def run(sup, clock, goal, seconds, rate=100.0, fresh=True):
    for _ in range(int(round(seconds * rate))):
        clock.sleep(1.0 / rate)
        sup.step(goal, fresh=fresh)


def test_start_ramps_in_from_the_present_pose_at_the_ramp_speed(rig):
    sim, group, sup, clock = rig(SafetyPolicy(ramp_speed=0.5))
    sim.servo(2).move_by_hand(1.2)
    clock.sleep(0.01)
    t0 = clock()
    sup.start([0.0, 0.2, 0.0], rate_hz=100.0)
    # 1.0 rad of knee at half of 2 rad/s: 1 s of the clock (within a tick), never faster
    assert 1.0 - 0.02 <= clock() - t0 <= 1.0 + 0.02
    assert all(torques(sim)) and np.allclose(group.limits.last_goal, [0.0, 0.2, 0.0], atol=1e-3)
    assert [e.kind for e in sup.events] == ["start", "ramped in"]
    sup.stop()
    assert not any(torques(sim)) and sup.summary()["safe_state_ok"]


def test_stale_input_is_held_then_the_run_stops_in_the_safe_state(rig):
    sim, group, sup, clock = rig(SafetyPolicy(input_timeout=0.1, hold_timeout=0.5))
    sup.start([0.0, 0.3, 0.0], rate_hz=100.0)
    run(sup, clock, [0.1, 0.4, 0.0], 0.3)
    held = group.limits.last_goal.copy()
    run(sup, clock, None, 0.2, fresh=False)               # the source went quiet: the last goal is held
    assert np.allclose(group.limits.last_goal, held) and "hold" in sup.counts
    with pytest.raises(SupervisorStop, match=r"stale input.*no fresh goal for 0\.5"):
        run(sup, clock, None, 1.0, fresh=False)
    assert sup.stop() == [] and not any(torques(sim))


def test_a_goal_that_is_not_a_number_counts_as_no_input(rig):
    sim, group, sup, clock = rig(SafetyPolicy(input_timeout=0.05, hold_timeout=0.2))
    sup.start([0.0, 0.3, 0.0], rate_hz=100.0)
    with pytest.raises(SupervisorStop, match="stale input"):
        run(sup, clock, [math.nan, 0.3, 0.0], 0.5)
    assert sup.counts["bad_input"] > 0
    sup.stop()


def test_a_re_powered_servo_stops_the_run_or_is_ramped_in_again(rig):
    sim, group, sup, clock = rig(SafetyPolicy(poll_hz=20.0))
    sup.start([0.0, 0.5, 0.0], rate_hz=100.0)
    sim.servo(2).set("Torque_Enable", 0)                   # what a servo that lost power comes back as
    with pytest.raises(SupervisorStop, match=r"torque off.*knee found torque-off"):
        run(sup, clock, [0.0, 0.5, 0.0], 0.2)
    sup.stop()
    assert not any(torques(sim))

    sim, group, sup, clock = rig(SafetyPolicy(poll_hz=20.0, on_fault="reenable"))
    sup.start([0.0, 0.5, 0.0], rate_hz=100.0)
    sim.servo(2).move_by_hand(0.0)
    sim.servo(2).set("Torque_Enable", 0)
    run(sup, clock, [0.0, 0.5, 0.0], 2.0)
    assert all(torques(sim)) and "reenable" in sup.counts and sup.counts["ramped in"] == 2
    assert np.allclose(group.read(), [0.0, 0.5, 0.0], atol=0.02)
    sup.stop()


def test_bus_errors_are_held_over_then_stop_the_run(rig):
    from drivers.sim import Faults

    faults = Faults()
    sim, group, sup, clock = rig(SafetyPolicy(transient_cycles=3, poll_hz=0.1), faults=faults)
    sup.start([0.0, 0.5, 0.0], rate_hz=100.0)
    faults.drop = 1.0                                      # every reply lost from now on
    for _ in range(3):
        run(sup, clock, [0.0, 0.5, 0.0], 0.01)             # goals still go out (a sync write has no reply) ...
        assert np.all(np.isnan(sup.read_present()))        # ... and a lost reading is held over, not the end
    run(sup, clock, [0.0, 0.5, 0.0], 0.01)
    with pytest.raises(SupervisorStop, match=r"stopped \(silent\): 4 readings in a row lost"):
        sup.read_present()                                 # a servo that stays silent stops the run
    faults.drop = 0.0
    assert sup.stop() == []


def test_an_unplugged_servo_is_held_then_re_enabled_when_it_answers_again(rig):
    sim, group, sup, clock = rig(SafetyPolicy(on_fault="reenable", poll_hz=20.0, hold_timeout=2.0))
    sup.start([0.0, 0.5, 0.0], rate_hz=100.0)
    sim.unplug(2)
    for _ in range(50):                                    # half a second without the knee
        run(sup, clock, [0.0, 0.5, 0.0], 0.01)
        sup.read_present()
    assert "silent" in sup.counts and all(sim.servo(i).torque for i in (1, 3))
    sim.plug(2)                                            # back, power-cycled: torque off
    for _ in range(100):
        run(sup, clock, [0.0, 0.5, 0.0], 0.01)
        sup.read_present()
    assert sup.counts["reenable"] == 1 and all(torques(sim))
    sup.stop()


def test_an_unreachable_servo_is_named_on_the_way_out(rig):
    sim, group, sup, clock = rig()
    sup.start([0.0, 0.5, 0.0], rate_hz=100.0)
    sim.unplug(3)
    assert sup.stop() == ["ankle"]
    assert not sim.servo(1).torque and not sim.servo(2).torque
    assert sup.summary()["safe_state_ok"] is False


def test_hot_servos_are_derated_then_stop_the_run(rig):
    sim, group, sup, clock = rig(SafetyPolicy(poll_hz=50.0, derate_temperature=60, stop_temperature=70))
    sup.start([0.0, 0.0, 0.0], rate_hz=100.0)
    sim.servo(1).temperature = 65.0                        # half way from derating to stopping
    run(sup, clock, [0.0, 0.0, 0.0], 0.1)
    assert sup.derate == pytest.approx(0.5, abs=0.05) and "derate" in sup.counts
    before = group.limits.last_goal.copy()
    run(sup, clock, [1.0, 0.0, 0.0], 0.1)                  # 0.1 s at half of 2 rad/s
    assert group.limits.last_goal[0] - before[0] == pytest.approx(0.1, abs=0.015)
    sim.servo(1).temperature = 71.0
    with pytest.raises(SupervisorStop, match="overheat"):
        run(sup, clock, [0.0, 0.0, 0.0], 0.1)
    sup.stop()
    assert not any(torques(sim))


def test_a_first_pose_that_is_not_a_number_is_refused_before_torque_on(rig):
    sim, group, sup, clock = rig()
    with pytest.raises(RobotError, match="first pose is not a number"):
        sup.start([0.0, math.inf, 0.0], rate_hz=100.0)
    assert not any(torques(sim))


def test_a_host_stall_that_fires_the_servos_watchdog_is_recovered_then_a_repeating_one_stops(rig):
    sim, group, sup, clock = rig(SafetyPolicy(poll_hz=20.0, hold_timeout=5.0), bus_watchdog=0.2)
    sup.start([0.0, 0.5, 0.0], rate_hz=100.0)
    assert sim.servo(1).get("Bus_Watchdog") == 10               # armed: 10 x 20 ms
    clock.sleep(0.5)                                             # the host stalls: no packet for 0.5 s
    run(sup, clock, [0.0, 0.5, 0.0], 0.01)
    assert sim.servo(2).watchdog_tripped or "watchdog" in sup.counts
    run(sup, clock, [0.2, 0.7, 0.0], 1.0)                        # recovered: goals accepted again
    assert sup.counts["watchdog"] == 1 and all(torques(sim))
    assert np.allclose(group.read(), [0.2, 0.7, 0.0], atol=0.02)
    with pytest.raises(SupervisorStop, match="watchdog"):
        for _ in range(4):                                       # a host that keeps stalling cannot drive
            clock.sleep(0.5)
            run(sup, clock, [0.2, 0.7, 0.0], 0.2)
    sup.stop()
    assert not any(torques(sim))
