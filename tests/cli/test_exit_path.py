"""Signals during a run and during its exit path: however they come (SIGTERM then SIGINT, a storm of both), every
servo ends torque-off and the command says once, in one line, that it was interrupted."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from drivers.sim import PtyEndpoint, SimBus

ROOT = Path(__file__).resolve().parents[2]
HUMANOID = (ROOT / "profiles" / "sim_humanoid.toml").read_text()


def soon(check, seconds=20.0):
    end = time.monotonic() + seconds
    while not check() and time.monotonic() < end:
        time.sleep(0.01)
    return check()


@pytest.fixture
def robot_on_a_pty(tmp_path):
    sim = SimBus("dynamixel2", "xm430-w350", "1-20")
    ep = PtyEndpoint(sim).start()
    p = tmp_path / "robot.toml"
    p.write_text(HUMANOID.replace("sim://dynamixel2?model=xm430-w350&ids=1-20", ep.path))
    yield sim, p
    ep.stop()


@pytest.mark.parametrize("storm", [[signal.SIGTERM], [signal.SIGTERM, signal.SIGINT],
                                   [signal.SIGINT, signal.SIGINT, signal.SIGTERM, signal.SIGINT],
                                   [signal.SIGTERM] * 3 + [signal.SIGINT] * 3])
def test_every_signal_storm_leaves_every_servo_torque_off(robot_on_a_pty, storm):
    sim, profile = robot_on_a_pty
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    p = subprocess.Popen([sys.executable, "-m", "marionette", "puppet", "--target", str(profile), "--duration", "60"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT, env=env)
    try:
        assert soon(lambda: all(sim.servo(i).torque for i in range(1, 21)) or p.poll() is not None), "never started"
        assert p.poll() is None, p.stderr.read()
        time.sleep(0.3)                                 # running: goals flowing
        for k, s in enumerate(storm):                   # the later ones land while the exit path runs
            if p.poll() is not None:
                break
            p.send_signal(s)
            time.sleep(0.002 * k)
        out, err = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130, err
    assert soon(lambda: not any(sim.servo(i).torque for i in range(1, 21)), 5.0), \
        [i for i in range(1, 21) if sim.servo(i).torque]
    lines = [s for s in err.splitlines() if s.startswith("marionette:")]
    assert sum("interrupted" in s for s in lines) == 1 and all("Traceback" not in s for s in err.splitlines()), err


def _as_a_background_job():
    # what a non-interactive shell does to a `cmd &` job: the child inherits these ignored (nohup would also ignore
    # SIGHUP, which marionette then keeps ignoring, as asked; this job's SIGTERM and SIGHUP are at their defaults,
    # whatever the test runner was started under)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGQUIT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGHUP, signal.SIG_DFL)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_a_background_job_with_sigint_ignored_still_unwinds_to_torque_off(robot_on_a_pty, sig):
    sim, profile = robot_on_a_pty
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    p = subprocess.Popen([sys.executable, "-m", "marionette", "puppet", "--target", str(profile), "--duration", "60"],
                         stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                         env=env, preexec_fn=_as_a_background_job)
    try:
        assert soon(lambda: all(sim.servo(i).torque for i in range(1, 21)) or p.poll() is not None), "never started"
        time.sleep(0.3)
        p.send_signal(sig)
        out, err = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130, err
    assert soon(lambda: not any(sim.servo(i).torque for i in range(1, 21)), 5.0)
    assert f"interrupted ({signal.Signals(sig).name})" in err, err
