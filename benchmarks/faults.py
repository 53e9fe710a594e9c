"""Faults: a supervised walk under injected bus faults, checked at the simulated servos, and the exit path under
signals. Prints one JSON object.

- soak: the shipped humanoid walks on simulated time with 1 % of replies dropped, 1 % corrupted and 1 % late, and
  one servo unplugged then plugged back (a power cycle) mid-run; goals outside the limits and goals faster than the
  slew limit are counted at the servos, on their clock (both must be 0);
- recovery: for each fault kind alone, the control cycles from the fault until the supervisor has the robot back
  at its source's pose (a servo re-powered, a servo silent for 0.3 s, a host stall that fires the servos' watchdog);
- exit path: N runs of `marionette puppet` on a pty-served humanoid interrupted by a signal storm during the exit
  path; each outcome is whether every servo ended torque-off.

    .venv/bin/python benchmarks/faults.py [--minutes 10] [--trials 5]
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from _common import machine  # noqa: E402
from retarget.soak import _Clock, soak  # noqa: E402
from robot.profile import load_profile  # noqa: E402

PROFILE = ROOT / "profiles" / "sim_humanoid.toml"


def recovery(kind: str) -> dict:
    """Cycles from one fault to the supervisor's 'ramped in' after it (the robot back at its source's pose)."""
    from retarget.drive import AnglesSource, drive
    from robot.hardware import Hardware
    from robot.twin import simulated_twin, twin_buses

    prof = load_profile(PROFILE)
    prof = replace(prof, safety=replace(prof.safety, on_fault="reenable", poll_hz=10.0))
    clock = _Clock()
    prof = simulated_twin(prof, clock=clock)
    (bus,) = twin_buses(prof).values()
    clock.bus = bus
    at = 1.0
    state = {"done": False}
    hold = np.zeros((400, len(prof.actuators)))

    def fault(frame):
        if state["done"] or frame.t < at:
            return
        state["done"] = True
        if kind == "repower":
            bus.servo(7).power_cycle()
        elif kind == "silent":
            bus.unplug(7)
            state["plug_at"] = frame.t + 0.3
        elif kind == "stall":
            clock.sleep(0.5)                    # the host goes quiet past the servos' 0.2 s watchdog
        state["t"] = frame.t

    def plug(frame):
        if "plug_at" in state and frame.t >= state["plug_at"]:
            bus.plug(7)
            del state["plug_at"]

    with Hardware(prof, clock=clock) as hw:
        run = drive(hw, AnglesSource(hold, prof.rate_hz), rate_hz=prof.rate_hz, duration=4.0, policy=prof.safety,
                    clock=clock, sleep=clock.sleep, sinks=[fault, plug])
    events = run.supervisor["events"]
    t0 = events[0]["t"]
    fault_t = t0 + state["t"]
    back = [e["t"] for e in events if e["kind"] == "ramped in" and e["t"] > fault_t]
    return {"fault": kind, "recovered": bool(back), "cycles": int(round((back[0] - fault_t) * prof.rate_hz))
            if back else None, "events": [e["kind"] for e in events if e["t"] >= fault_t]}


def exit_trials(n: int) -> list[dict]:
    from drivers.sim import PtyEndpoint, SimBus

    out = []
    storms = [[signal.SIGTERM, signal.SIGINT], [signal.SIGINT, signal.SIGINT, signal.SIGTERM],
              [signal.SIGTERM] * 3 + [signal.SIGINT] * 3]
    text = PROFILE.read_text()
    for k in range(n):
        sim = SimBus("dynamixel2", "xl430-w250", "1-20")
        ep = PtyEndpoint(sim).start()
        prof = Path(f"/tmp/marionette-faults-{os.getpid()}-{k}.toml")
        prof.write_text(text.replace("sim://dynamixel2?model=xl430-w250&ids=1-20", ep.path))
        p = subprocess.Popen([sys.executable, "-m", "marionette", "puppet", "--target", str(prof), "--duration", "60"],
                             cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        try:
            end = time.monotonic() + 30
            while time.monotonic() < end and not all(sim.servo(i).torque for i in range(1, 21)):
                time.sleep(0.01)
            time.sleep(0.2 + 0.1 * k)
            storm = storms[k % len(storms)]
            for j, s in enumerate(storm):
                if p.poll() is None:
                    p.send_signal(s)
                time.sleep(0.001 * j)
            p.wait(timeout=30)
            time.sleep(0.1)
            on = [i for i in range(1, 21) if sim.servo(i).torque]
            out.append({"signals": [signal.Signals(s).name for s in storm], "exit": p.returncode,
                        "all_torque_off": not on, "left_on": on})
        finally:
            if p.poll() is None:
                p.kill()
            ep.stop()
            prof.unlink(missing_ok=True)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--minutes", type=float, default=10.0, help="simulated minutes of the soak")
    ap.add_argument("--trials", type=int, default=5, help="signal-storm trials of the exit path")
    args = ap.parse_args()
    load = os.getloadavg()
    t = time.perf_counter()
    s = soak(load_profile(PROFILE), args.minutes * 60.0, unplug=(7, 30.0, 0.5))
    soak_wall = time.perf_counter() - t
    result = {
        "benchmark": "faults",
        "soak": {"simulated_s": args.minutes * 60.0, "wall_s": round(soak_wall, 1),
                 "faults": "drop=0.01,corrupt=0.01,late=0.01 per reply; servo 7 unplugged 30.0-30.5 s",
                 "goals_outside_limits": s.outside_limits, "goals_over_slew_limit": s.over_slew,
                 "must_be": 0, "ticks": s.run.stats.ticks, "late_ticks": s.run.stats.overruns,
                 "supervisor": s.run.supervisor["counts"], "safe_state_ok": s.run.supervisor["safe_state_ok"],
                 "bus": {k: v for k, v in s.bus_stats.items() if v}},
        "recovery": [recovery(k) for k in ("repower", "silent", "stall")],
        "exit_path": exit_trials(args.trials),
        "load_average": {"start": [round(x, 2) for x in load], "end": [round(x, 2) for x in os.getloadavg()]},
        "machine": machine(),
    }
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
