"""MIT-mode CAN cycle time: one command frame to each motor and its reply back, for 12 and 20 motors.

On python-can ``virtual`` (simulated motors served by a thread of this process) and on ``udp_multicast`` over
loopback (simulated motors in another process, ``drivers.can.tools.serve``). Beside each: the 1 Mbit/s wire limit
for 2N standard 8-byte frames (111 bits a frame unstuffed, ~130 with worst-case-ish bit stuffing), and, as the
baseline measured in the same run, a bare python-can echo of the same frames on the same transport (no codec, no
motor physics), which is the floor this transport puts under any driver.
Run: .venv/bin/python benchmarks/can.py [--cycles N]
"""
from __future__ import annotations

import argparse
import json
import os
import random
import select
import signal
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
# This file is named can.py: its folder must not stand first on the path, or python-can's ``can`` is this script.
sys.path[:] = [str(ROOT)] + [p for p in sys.path if Path(p or ".").resolve() != HERE]
sys.path.append(str(HERE))
from _common import machine  # noqa: E402

import can  # noqa: E402

from drivers.can import Command, MitBus  # noqa: E402
from drivers.can.sim import SimMitBus  # noqa: E402
from drivers.can.transport import open_can  # noqa: E402

MODEL = "damiao-dm4310"
BITRATE = 1_000_000
FRAME_BITS = (111, 130)
ECHO = r"""
import sys
from drivers.can.transport import open_can
import can
bus = open_can("udp_multicast", sys.argv[1])
print("ready", flush=True)
while True:
    m = bus.recv(0.5)
    if m is not None and m.arbitration_id < 0x80:
        bus.send(can.Message(arbitration_id=m.arbitration_id + 0x80, data=m.data, is_extended_id=False))
"""


def wire_limit(n: int) -> dict:
    lo, hi = (2 * n * bits / BITRATE for bits in FRAME_BITS)
    return {"wire_cycle_us": [round(lo * 1e6, 1), round(hi * 1e6, 1)], "wire_limit_hz": [round(1 / hi), round(1 / lo)]}


def summary(samples: list[float]) -> dict:
    samples = sorted(samples)
    p90 = samples[int(0.9 * len(samples))]
    return {"p50_us": round(statistics.median(samples) * 1e6, 1), "p90_us": round(p90 * 1e6, 1),
            "best_us": round(samples[0] * 1e6, 1), "hz_p50": round(1 / statistics.median(samples))}


def time_mit(bus: MitBus, n: int, cycles: int) -> dict:
    ids = list(range(1, n + 1))
    assert len(bus.enable(ids, timeout=2.0)) == n, "not every motor answered enable"
    cmds = {i: Command(p=0.1, kp=10.0, kd=0.5) for i in ids}
    samples, missing = [], 0
    for _ in range(cycles):
        t = time.perf_counter()
        got = bus.command(cmds, timeout=0.1)
        samples.append(time.perf_counter() - t)
        missing += n - len(got)
    bus.disable(ids, timeout=2.0)
    return {**summary(samples), "missing_replies": missing}


def time_echo(bus: can.BusABC, n: int, cycles: int) -> dict:
    samples = []
    frames = [can.Message(arbitration_id=i, data=bytes(8), is_extended_id=False) for i in range(1, n + 1)]
    for _ in range(cycles):
        t = time.perf_counter()
        for f in frames:
            bus.send(f)
        got = 0
        while got < n:
            m = bus.recv(0.1)
            if m is None:
                break
            got += m.arbitration_id > 0x80
        samples.append(time.perf_counter() - t)
    return summary(samples)


def virtual(n: int, cycles: int) -> dict:
    channel = f"bench-{n}"
    with SimMitBus("virtual", channel, MODEL, range(1, n + 1)), MitBus(dict.fromkeys(range(1, n + 1), MODEL),
                                                                       channel=channel) as bus:
        mit = time_mit(bus, n, cycles)
    a, b = open_can("virtual", f"echo-{n}"), open_can("virtual", f"echo-{n}")
    stop = threading.Event()

    def echo():
        while not stop.is_set():
            m = b.recv(0.05)
            if m is not None:
                b.send(can.Message(arbitration_id=m.arbitration_id + 0x80, data=m.data, is_extended_id=False))
    th = threading.Thread(target=echo, daemon=True)
    th.start()
    base = time_echo(a, n, cycles)
    stop.set()
    th.join()
    a.shutdown()
    b.shutdown()
    return {"mit": mit, "baseline_echo": base}


def _start(args: list[str]) -> subprocess.Popen:
    p = subprocess.Popen([sys.executable, *args], cwd=ROOT, stdout=subprocess.PIPE, text=True)
    if not select.select([p.stdout], [], [], 60)[0]:
        p.kill()
        raise SystemExit("simulator did not start")
    p.stdout.readline()
    return p


def _stop(p: subprocess.Popen) -> None:
    p.send_signal(signal.SIGTERM)
    try:
        p.wait(10)
    except subprocess.TimeoutExpired:
        p.kill()
        p.wait()


def multicast(n: int, cycles: int) -> dict:
    group = f"239.{random.randint(100, 200)}.{os.getpid() % 250}.{n}"
    code = (f"from drivers.can.tools import serve; "
            f"raise SystemExit(serve('udp_multicast', {group!r}, {MODEL!r}, '1-{n}'))")
    p = _start(["-c", code])
    try:
        with MitBus(dict.fromkeys(range(1, n + 1), MODEL), interface="udp_multicast", channel=group) as bus:
            mit = time_mit(bus, n, cycles)
    finally:
        _stop(p)
    p = _start(["-c", ECHO, group + "1"])
    try:
        bus = open_can("udp_multicast", group + "1")
        base = time_echo(bus, n, cycles)
        bus.shutdown()
    finally:
        _stop(p)
    return {"mit": mit, "baseline_echo": base}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cycles", type=int, default=2000)
    args = ap.parse_args()
    out = {"benchmark": "can", "what": "MIT command + reply cycle, N motors (damiao-dm4310 simulated)",
           "bitrate": BITRATE, "frame_bits": list(FRAME_BITS), "cycles": args.cycles, "machine": machine(),
           "load_average": [round(x, 2) for x in os.getloadavg()], "baseline": "baseline_echo", "results": {}}
    for n in (12, 20):
        out["results"][str(n)] = {**wire_limit(n), "virtual": virtual(n, args.cycles),
                                  "udp_multicast": multicast(n, args.cycles)}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
