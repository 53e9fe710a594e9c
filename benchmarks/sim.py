"""Software cost and wire-timing fidelity of the simulated bus: ``.venv/bin/python benchmarks/sim.py`` prints one
JSON line.

Figures (20 XL430s, Present Position sync read + Goal Position sync write per cycle, servos moving):
``sim_only_us`` the simulator's own cost per cycle (bytes in, bytes out, physics); ``sdk_url_us`` the unmodified
dynamixel_sdk through ``sim://`` in-process; ``sdk_pty_us`` the same through a pseudo-terminal (the baseline: how
any other program reaches the simulator); ``wire_efficiency`` the cycle rate the SDK reaches on a wire-timed bus
(1 Mbaud, return delay 0) as a fraction of the 28 + 21N byte wire limit, in-process through ``sim://`` and
(``wire_efficiency_pty_process``) through a pty served by another process. Each figure is the best of several runs,
because this is usually measured on a shared machine.
"""
from __future__ import annotations

import json
import multiprocessing
import os
import platform
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))   # run as a script from anywhere, like the others
from drivers.codec import dynamixel2 as dx  # noqa: E402
from drivers.sim import PtyEndpoint, SimBus, forget, register, url_port_handler  # noqa: E402

IDS = list(range(1, 21))
FAILED = [0]   # SDK cycles that timed out during this run


def _best(fn, n: int, reps: int) -> float:
    best = float("inf")
    for _ in range(reps):
        t = time.perf_counter()
        for k in range(n):
            fn(k)
        best = min(best, (time.perf_counter() - t) / n)
    return best


def _sdk_cycle(port):
    import dynamixel_sdk as dxl
    ph = dxl.PacketHandler(2.0)
    for i in IDS:
        ph.write1ByteTxRx(port, i, 64, 1)
    gr = dxl.GroupSyncRead(port, ph, 132, 4)
    gw = dxl.GroupSyncWrite(port, ph, 116, 4)
    for i in IDS:
        gr.addParam(i)
        gw.addParam(i, list((2048).to_bytes(4, "little")))

    def cycle(k):
        if gr.txRxPacket() != dxl.COMM_SUCCESS:
            # On a loaded 2-core machine the serving side can miss a scheduling slice longer than the SDK's
            # timeout; count it (it shows in the figure as a slow cycle) rather than abort the run.
            FAILED[0] += 1
        for i in IDS:
            gw.changeParam(i, list((2048 + (k % 200)).to_bytes(4, "little")))
        gw.txPacket()
    return cycle


def _serve_timed(conn) -> None:
    bus = SimBus("dynamixel2", "xl430-w250", IDS, wire_timing=True)
    for s in bus.servos:
        s.set("Return_Delay_Time", 0)
    ep = PtyEndpoint(bus)
    conn.send(ep.path)
    ep.serve_forever()


def run(n: int = 100, reps: int = 20) -> dict:
    import dynamixel_sdk as dxl
    out: dict = {"servos": len(IDS), "machine": {"nproc": os.cpu_count(), "python": platform.python_version()}}

    bus = SimBus("dynamixel2", "xl430-w250", IDS)
    for s in bus.servos:
        s.write(64, b"\x01")
    sr = dx.sync_read(132, 4, IDS)
    sws = [dx.sync_write(116, 4, {i: (2048 + k).to_bytes(4, "little") for i in IDS}) for k in range(200)]

    def raw(k):
        bus.write(sr)
        bus.read()
        bus.write(sws[k % 200])
    out["sim_only_us"] = round(_best(raw, n, reps) * 1e6, 1)

    url = "sim://dynamixel2?name=bench-url"
    register(url, SimBus("dynamixel2", "xl430-w250", IDS))
    port = url_port_handler(dxl.PortHandler, url)
    port.openPort()
    out["sdk_url_us"] = round(_best(_sdk_cycle(port), n, reps) * 1e6, 1)
    port.closePort()
    forget(url)

    with PtyEndpoint(SimBus("dynamixel2", "xl430-w250", IDS)) as ep:
        port = dxl.PortHandler(ep.path)
        port.openPort()
        out["sdk_pty_us"] = round(_best(_sdk_cycle(port), n // 2, max(3, reps // 4)) * 1e6, 1)
        port.closePort()

    url = "sim://dynamixel2?name=bench-wire&wire_timing=1"
    timed = register(url, SimBus("dynamixel2", "xl430-w250", IDS, wire_timing=True))
    for s in timed.servos:
        s.set("Return_Delay_Time", 0)
    port = url_port_handler(dxl.PortHandler, url)
    port.openPort()
    limit_s = (28 + 21 * len(IDS)) * 10 / 1_000_000
    cycle_s = _best(_sdk_cycle(port), 50, 5)
    port.closePort()
    forget(url)
    out["wire_limit_hz"] = round(1 / limit_s, 1)
    out["wire_timed_hz"] = round(1 / cycle_s, 1)
    out["wire_efficiency"] = round(limit_s / cycle_s, 3)

    # The same through a pty served by another process, as `marionette sim serial --wire-timing` does.
    ctx = multiprocessing.get_context("fork")
    parent, child = ctx.Pipe()
    proc = ctx.Process(target=_serve_timed, args=(child,), daemon=True)
    proc.start()
    try:
        port = dxl.PortHandler(parent.recv())
        port.openPort()
        cycle_s = _best(_sdk_cycle(port), 50, 5)
        port.closePort()
    finally:
        proc.terminate()
        proc.join(5)
    out["wire_efficiency_pty_process"] = round(limit_s / cycle_s, 3)
    out["sdk_failed_cycles"] = FAILED[0]
    out["baseline"] = "sdk_pty_us"
    return out


if __name__ == "__main__":
    print(json.dumps(run(*(int(a) for a in sys.argv[1:3]))))
