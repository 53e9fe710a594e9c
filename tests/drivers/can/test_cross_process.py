"""Simulated motors in another process, over python-can udp_multicast on loopback."""
import json
import os
import random
import select
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from drivers.can import Command, MitBus
from drivers.can.tools import scan

ROOT = Path(__file__).resolve().parents[3]
MODEL = "damiao-dm4310"
START_S = 60.0     # bound on the simulator's start (imports on a busy 2-core machine), not a timing assertion


@pytest.fixture
def served():
    group = f"239.{random.randint(100, 200)}.{os.getpid() % 250}.{random.randint(1, 250)}"
    code = f"from drivers.can.tools import serve; raise SystemExit(serve('udp_multicast', {group!r}, {MODEL!r}, '1-3'))"
    proc = subprocess.Popen([sys.executable, "-c", code], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        ready, _, _ = select.select([proc.stdout], [], [], START_S)
        assert ready, "simulator printed nothing"
        line = json.loads(proc.stdout.readline())
        yield proc, line
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        proc.stdout.close()
        proc.stderr.close()


def test_enable_command_read_disable_across_processes(served):
    proc, line = served
    assert line["interface"] == "udp_multicast" and line["vendor"] == MODEL and line["ids"] == [1, 2, 3]
    assert line["reply_id_offset"] == 0x80
    assert [r["id"] for r in scan("udp_multicast", line["channel"], MODEL, "1-5", timeout=1.0)] == [1, 2, 3]
    with MitBus(dict.fromkeys(line["ids"], MODEL), interface="udp_multicast", channel=line["channel"],
                timeout=2.0) as bus:
        assert all(r.err == 1 for r in bus.enable().values())
        # real time on the other side: command until the joint is there, a bounded number of rounds
        for _ in range(2000):
            replies = bus.command({i: Command(p=0.5, kp=20.0, kd=1.0) for i in line["ids"]})
            if all(abs(r.p - 0.5) < 0.01 for r in replies.values()) and len(replies) == 3:
                break
        assert sorted(replies) == [1, 2, 3]
        assert [r.p for r in replies.values()] == pytest.approx([0.5] * 3, abs=0.01)
        assert all(r.err == 0 for r in bus.disable().values())
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=20) == 0
