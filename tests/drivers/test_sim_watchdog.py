"""The simulated Dynamixel X bus watchdog, as the unmodified SDK and a killed client process meet it, on the
simulator's (fake) clock: no instruction for Bus_Watchdog x 20 ms and the servo holds where it is, refuses goals
until 0 is written, and keeps its torque on."""
import os
import select
import signal
import subprocess
import sys

import dynamixel_sdk as dxl
import pytest

from drivers.sim import PtyEndpoint, SimBus

from .conftest import sdk_on_pty

DATA_RANGE = 4
TORQUE, WATCHDOG, PROFILE_VELOCITY, GOAL, PRESENT = 64, 98, 112, 116, 132


@pytest.fixture(autouse=True)
def patient_sdk(monkeypatch):
    """Headroom for the serving thread on a loaded machine (nothing here expects a timeout)."""
    monkeypatch.setattr(dxl.port_handler, "LATENCY_TIMER", 100)


def test_the_watchdog_stops_a_silent_hosts_servo_and_holds_until_cleared(clock):
    bus = SimBus("dynamixel2", "xl430-w250", "1", clock=clock)
    servo = bus.servo(1)
    with sdk_on_pty(bus) as (port, ph):
        ok = (dxl.COMM_SUCCESS, 0)
        assert ph.write4ByteTxRx(port, 1, PROFILE_VELOCITY, 40) == ok        # ~1 rad/s: a move of seconds
        assert ph.write1ByteTxRx(port, 1, TORQUE, 1) == ok
        assert ph.write4ByteTxRx(port, 1, GOAL, 3000) == ok
        assert ph.write1ByteTxRx(port, 1, WATCHDOG, 10) == ok                # 200 ms
        clock.advance(0.15)
        moving = ph.read4ByteTxRx(port, 1, PRESENT)[0]                       # a packet: the watchdog starts over
        assert 2048 < moving < 3000
        clock.advance(0.5)                                                   # the host says nothing for 0.5 s
        held = ph.read4ByteTxRx(port, 1, PRESENT)[0]
        assert servo.watchdog_fired_at == pytest.approx(0.35)
        assert moving < held < 3000
        clock.advance(1.0)
        assert ph.read4ByteTxRx(port, 1, PRESENT)[0] == held                 # stopped, not still going
        assert ph.read1ByteTxRx(port, 1, WATCHDOG) == (0xFF, dxl.COMM_SUCCESS, 0)
        assert ph.read4ByteTxRx(port, 1, GOAL) == (held, dxl.COMM_SUCCESS, 0)   # its goal is where it is
        assert ph.read1ByteTxRx(port, 1, TORQUE) == (1, dxl.COMM_SUCCESS, 0)    # and it holds there
        assert ph.write4ByteTxRx(port, 1, GOAL, 2500) == (dxl.COMM_SUCCESS, DATA_RANGE)
        assert ph.write1ByteTxRx(port, 1, WATCHDOG, 5) == (dxl.COMM_SUCCESS, DATA_RANGE)   # only 0 clears it
        assert ph.write1ByteTxRx(port, 1, WATCHDOG, 0) == ok
        assert ph.write4ByteTxRx(port, 1, GOAL, 2500) == ok
        clock.advance(5.0)
        assert ph.read4ByteTxRx(port, 1, PRESENT)[0] == 2500                 # goals obeyed again, nothing armed


def test_a_killed_client_leaves_its_servos_stopped_within_the_watchdog_time(clock):
    """A client enables torque through the robot's serial group (which arms the watchdog at 0.2 s), sends a far
    goal, and is killed with SIGKILL: no exit path of its own runs, and the servo still stops."""
    bus = SimBus("dynamixel2", "xl430-w250", "1-2", clock=clock)
    client = (
        "import sys\n"
        "from drivers import open_bus\n"
        "from robot.serial_group import Joint, SerialGroup\n"
        "bus = open_bus(sys.argv[1], 'dynamixel2', latency_ms=100)\n"
        "group = SerialGroup(bus, [Joint('a', 1, -3.0, 3.0, 1.0), Joint('b', 2, -3.0, 3.0, 1.0)], bus_watchdog=0.2)\n"
        "group.enable()\n"
        "bus.sync_write([1, 2], 'Goal_Position', [3000, 1000])\n"
        "print('moving', flush=True)\n"
        "sys.stdin.read()\n")
    with PtyEndpoint(bus) as ep:
        p = subprocess.Popen([sys.executable, "-c", client, ep.path], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=dict(os.environ, PYTHONUNBUFFERED="1"))
        try:
            ready, _, _ = select.select([p.stdout], [], [], 60)
            assert ready and p.stdout.readline().strip() == "moving", p.stderr.read() if not ready else ""
            last_packet = clock()
            os.kill(p.pid, signal.SIGKILL)
            p.wait(timeout=30)
        finally:
            if p.poll() is None:
                p.kill()
                p.wait(timeout=30)
            p.stdin.close()
            p.stdout.close()
            p.stderr.close()
        assert all(s.torque and s.get("Bus_Watchdog") == 10 for s in bus.servos)
        clock.advance(0.1)
        bus.step()
        assert all(abs(s.present_ticks() - 2048) > 1 for s in bus.servos)     # on their way
        clock.advance(0.4)
        bus.step()
        stopped = [s.present_ticks() for s in bus.servos]
        clock.advance(2.0)
        bus.step()
        for s, where in zip(bus.servos, stopped):
            assert s.watchdog_fired_at - last_packet == pytest.approx(0.2)
            assert s.present_ticks() == where and s.torque and s.get("Bus_Watchdog") == 0xFF
            assert abs(where - s.get("Goal_Position")) < 1                    # holding, far from 3000 / 1000
            assert 1100 < where < 2900
