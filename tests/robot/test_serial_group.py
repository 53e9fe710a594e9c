"""SerialGroup: radians in and out, goals held to joint limits and slew limits, the safe state on every way out."""
import math
import time

import numpy as np
import pytest

from drivers import BusError
from drivers import open_bus
from drivers.calibration import JointCalibration, centre_seam
from robot import LimitError, RobotError
from robot.serial_group import Joint, SerialGroup
from drivers.sim import SimBus, forget, register

TICKS_PER_RAD = 4096 / (2 * math.pi)


@pytest.fixture
def sim_url(request):
    urls = []

    def make(protocol="dynamixel2", model="xl430-w250", ids="1-3"):
        u = f"sim://{protocol}?model={model}&ids={ids}&name={request.node.name}-{len(urls)}"
        urls.append(u)
        return u, register(u, SimBus(protocol, model, ids, clock=FakeClock()))

    yield make
    for u in urls:
        forget(u)


class FakeClock:
    """The servos' physics clock, moved on by :func:`settle` (the group's slew checks keep real time)."""

    def __init__(self):
        self.t = 10.0

    def __call__(self):
        return self.t


class GroupClock:
    """The group's slew clock, moved on only by the test (no test here waits on the machine's clock)."""

    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t

    def advance(self, dt):
        self.t += dt


def settle(sim, dt=0.01):
    sim.clock.t += dt
    sim.step()


def joints3(cals=(None, None, None)):
    return [Joint("hip", 1, -0.5, 0.5, 2.0, cals[0]), Joint("knee", 2, 0.0, 2.0, 2.0, cals[1]),
            Joint("ankle", 3, -0.8, 0.8, 2.0, cals[2])]


def test_reads_radians_and_writes_goals_in_one_sync_write(sim_url):
    url, sim = sim_url()
    clock = GroupClock()
    with SerialGroup(open_bus(url, "dynamixel2"), joints3(), clock=clock) as g:
        sim.servo(2).move_by_hand(0.6)
        settle(sim)
        assert np.allclose(g.read(), [0, 0.6, 0], atol=1 / TICKS_PER_RAD)
        g.enable()
        assert all(sim.servo(i).torque for i in (1, 2, 3))
        assert sim.servo(2).get("Goal_Position") == round(2048 + 0.6 * TICKS_PER_RAD)  # holds where it was
        settle(sim, 0.5)
        assert np.allclose(g.read(), [0, 0.6, 0], atol=1 / TICKS_PER_RAD)  # no jump on torque on
        clock.advance(0.03)
        sent = g.write([0.02, 0.62, -0.02])
        assert np.allclose(sent, [0.02, 0.62, -0.02])
        g.bus.ping(1)
        assert [sim.servo(i).get("Goal_Position") for i in (1, 2, 3)] == \
            [round(2048 + a * TICKS_PER_RAD) for a in (0.02, 0.62, -0.02)]
    assert not any(sim.servo(i).torque for i in (1, 2, 3))  # safe state: torque off


def test_goal_outside_a_joint_limit_is_refused_and_nothing_is_sent(sim_url):
    url, sim = sim_url()
    with SerialGroup(open_bus(url, "dynamixel2"), joints3()) as g:
        g.enable()
        before = [sim.servo(i).get("Goal_Position") for i in (1, 2, 3)]
        with pytest.raises(LimitError, match=r"knee: goal -0.1000 rad is outside its limits 0.0000..2.0000"):
            g.write([0.0, -0.1, 0.0])
        with pytest.raises(LimitError, match="ankle: goal is nan"):
            g.write([0.0, 0.0, float("nan")])
        g.bus.ping(1)
        assert [sim.servo(i).get("Goal_Position") for i in (1, 2, 3)] == before


def test_goal_faster_than_the_slew_limit_is_refused_or_clamped(sim_url):
    url, sim = sim_url()
    clock = GroupClock()
    with SerialGroup(open_bus(url, "dynamixel2"), joints3(), clock=clock) as g:
        g.enable()
        with pytest.raises(LimitError, match=r"hip: a step of 0.4000 rad .* exceeds its slew limit of 2.000 rad/s"):
            g.write([0.4, 0.0, 0.0])
        clock.advance(0.01)
        sent = g.write([0.4, 0.0, 0.0], clamp=True)
        # exactly max_velocity x the time since the last goal
        assert np.allclose(sent, [2.0 * 0.01, 0.0, 0.0])
        clock.advance(10.0)   # a stalled loop earns no bigger jump than one max_step_time's worth
        again = g.write([0.4, 0.0, 0.0], clamp=True)
        assert np.isclose(again[0] - sent[0], 2.0 * g.limits.max_step_time)
        with pytest.raises(RobotError, match="torque is off"):
            g.disable()
            g.write(sent)


def test_move_to_reaches_the_goal_at_the_slew_limit(sim_url):
    url, sim = sim_url()
    clock = GroupClock()
    with SerialGroup(open_bus(url, "dynamixel2"), joints3(), clock=clock) as g:
        g.enable()
        t0 = clock()
        sent = g.move_to([0.3, 0.5, -0.3], rate_hz=200, sleep=clock.advance)
        assert np.allclose(sent, [0.3, 0.5, -0.3], atol=1e-3)
        # the knee's 0.5 rad at 2 rad/s takes 0.25 s of the group's clock, to within one tick
        assert 0.25 - 0.005 <= clock() - t0 <= 0.25 + 0.005 + 1e-9
        with pytest.raises(LimitError, match="knee"):
            g.move_to([0.0, 3.0, 0.0])


def test_an_exception_inside_the_block_still_leaves_torque_off(sim_url):
    url, sim = sim_url()
    with pytest.raises(RuntimeError, match="boom"):
        with SerialGroup(open_bus(url, "dynamixel2"), joints3()) as g:
            g.enable()
            raise RuntimeError("boom")
    assert not any(sim.servo(i).torque for i in (1, 2, 3))


def test_hold_safe_state_keeps_torque(sim_url):
    url, sim = sim_url()
    with SerialGroup(open_bus(url, "dynamixel2"), joints3(), safe_state="hold") as g:
        g.enable()
    assert all(sim.servo(i).torque for i in (1, 2, 3))


def test_check_names_missing_actuators(sim_url):
    url, sim = sim_url()
    sim.unplug(3)
    with SerialGroup(open_bus(url, "dynamixel2"), joints3()) as g:
        with pytest.raises(BusError, match=r"no answer from ankle \(ID 3\)"):
            g.check()
    wrong = joints3()
    wrong[0].model = "xm430-w350"
    with SerialGroup(open_bus(url, "dynamixel2"), wrong) as g:
        with pytest.raises(BusError, match=r"hip \(ID 1\) .* is a xl430-w250, but the profile says xm430-w350"):
            g.check()
    with SerialGroup(open_bus(url, "dynamixel2", 57600), joints3()) as g:  # the servos listen at 1 Mbaud
        with pytest.raises(BusError, match=r"no servo answers .*57600 baud.*--all-bauds"):
            g.check()


def test_calibrated_travel_across_the_seam_reads_and_drives_wrap_free(sim_url):
    # An STS3215 puppet joint whose travel runs through the encoder's 0/4095 seam.
    url, sim = sim_url("feetech-sts", "sts3215", "1")
    raw = JointCalibration(zero=3900, direction=1, range_min=3500, range_max=200)  # readings with offset 0
    assert raw.crosses_seam
    cal = centre_seam(raw, offset_sign=-1)
    assert not cal.crosses_seam
    joint = [Joint("wrist", 1, -1.0, 1.0, 3.0, cal)]
    with SerialGroup(open_bus(url, "feetech-sts"), joint) as g:
        assert g.apply_homing() == ["wrist"]      # a fresh (or swapped) servo gets the profile's offset
        assert g.apply_homing() == []
        for angle in (-0.5, 0.0, 0.3, 0.6):       # 0.3 rad and up lie past the raw seam
            sim.servo(1).move_by_hand((3900 - 2048) / TICKS_PER_RAD + angle)
            settle(sim)
            assert abs(g.read()[0] - angle) <= 1.5 / TICKS_PER_RAD
        lo, hi = g.lower[0], g.upper[0]
        # the calibrated travel (3500 .. 4096 + 200 around zero 3900) is narrower than the profile's -1..1 rad
        assert lo == pytest.approx(-400 / TICKS_PER_RAD) and hi == pytest.approx(396 / TICKS_PER_RAD)
        ticks = g.table.to_ticks(np.array([[lo], [0.0], [0.6], [hi]]))[:, 0]
        assert np.all(np.diff(ticks) > 0)          # goals never wrap through the seam


def test_an_overloaded_servo_is_named_and_no_more_goals_are_sent(sim_url):
    url, sim = sim_url()
    with SerialGroup(open_bus(url, "dynamixel2"), joints3()) as g:
        g.enable()
        sim.servo(2).external_torque = 3.0  # twice the XL430's stall torque, held
        for _ in range(20):
            settle(sim, 0.1)
            g.read()
        assert g.faults() == {"knee": "overload"}
        goal_before = sim.servo(1).get("Goal_Position")
        with pytest.raises(RobotError, match=r"knee \(ID 2\) reports overload: .*power-cycle.*nothing was sent"):
            g.write(g.last_goal)
        g.bus.ping(1)
        assert sim.servo(1).get("Goal_Position") == goal_before


CLIENT = r"""
import sys, time
from drivers import open_bus
from robot.serial_group import Joint, SerialGroup
with SerialGroup(open_bus(sys.argv[1], "dynamixel2"), [Joint("hip", 1, -0.5, 0.5, 2.0)]) as g:
    g.enable()
    print("enabled", flush=True)
    time.sleep(30)
"""


def test_a_killed_process_still_leaves_torque_off():
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    from drivers.sim import PtyEndpoint
    sim = SimBus("dynamixel2", "xl430-w250", "1")
    ep = PtyEndpoint(sim).start()
    root = Path(__file__).resolve().parents[2]
    p = subprocess.Popen([sys.executable, "-c", CLIENT, ep.path], stdout=subprocess.PIPE, text=True, cwd=root,
                         env=dict(os.environ, PYTHONPATH=str(root)))
    def soon(check):
        # torque on/off goes out as a sync write, which nothing answers: the client can print or exit before this
        # process's serving thread has taken the bytes off the pty (on a loaded machine, tens of ms later)
        t_end = time.monotonic() + 5.0
        while not check() and time.monotonic() < t_end:
            time.sleep(0.005)
        return check()

    try:
        assert p.stdout.readline().strip() == "enabled"
        assert soon(lambda: sim.servo(1).torque)
        p.send_signal(signal.SIGTERM)
        p.wait(timeout=20)
        assert soon(lambda: not sim.servo(1).torque)
    finally:
        if p.poll() is None:
            p.kill()
        ep.stop()
