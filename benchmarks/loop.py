"""The realtime loop end to end: a puppet (6 simulated Feetech STS3215) retargeted onto a humanoid (20 simulated
Dynamixel XL430) through ``retarget.drive.drive`` and ``PuppetSource``, as ``marionette drive --puppet`` runs it,
with the simulators' wire timing on at 1 Mbaud (bytes at 10 bits each, plus each servo's return delay).

Printed: the achieved loop rate, the latency from the start of the puppet's read to the humanoid's goal written
(p50/p99; to the host's write returning, and to the last byte of the sync write reaching the servos on the
simulator's wire model), where a tick's time goes (read puppet, retarget, supervise + write, read back, the rest),
and what the MCAP recorder (``retarget.record.McapRecorder`` attached as the recording pipeline attaches it) costs a
tick. Beside them, the wire limit computed here: the bytes of one tick's three packets (the puppet's sync read, the
humanoid's sync write and its read-back sync read, REFERENCE.md section 1) at 10 bits a byte, plus return delays.

The runs set every return delay to 0 (what a tuned robot uses; ``benchmarks/bus.py`` does the same). The wire limit
with the factory delays (XL430 500 us, STS3215 0) is computed beside it, not run: with 500 us a reply, the driver's
reply allowance on a ``sim://`` port gives up on the humanoid's sync read part-way (NoReply with 13-15 of 20 in).
With wire timing the sync write's bytes are still on the wire when the read-back starts, so the read back carries
the write's wire time; "latency to goal at servos" is when the simulator's wire model has the write's last byte
delivered.
Runs with and without the recorder alternate at the profile's 100 Hz, so both see the same load on a shared
machine; then one pair runs flat out (scheduled at twice the wire limit) for the rate the loop can reach.
Run: .venv/bin/python benchmarks/loop.py [--ticks N]   (bounded: about 35 s at the default 500 ticks)
"""
from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import machine, sync_bytes  # noqa: E402

import drivers.sim as sim  # noqa: E402
from retarget.drive import PuppetSource, drive  # noqa: E402
from retarget.record import McapRecorder  # noqa: E402
from robot.hardware import Hardware  # noqa: E402
from robot.profile import load_profile  # noqa: E402
from robot.sim_hand import SimHand  # noqa: E402
from robot.twin import simulated_twin  # noqa: E402

PUPPET, ROBOT = ROOT / "profiles/sim_puppet_arm.toml", ROOT / "profiles/sim_humanoid.toml"


def sim_buses(profile):
    """The SimBus behind each of a twin's buses."""
    return [sim.bus_for_url(spec.port) for spec in profile.buses.values()]


def wire_limit(puppet, robot) -> dict:
    """One tick's wire time: the puppet's sync read, the humanoid's sync write and read-back sync read, at 10 bits a
    byte at each bus's baud, plus the return delay of every reply (as the simulated servos have it set)."""
    parts = {}
    for name, profile, packets in (("puppet_sync_read", puppet, ("read",)),
                                   ("humanoid_sync_write+sync_read", robot, ("write", "read"))):
        (bus,) = sim_buses(profile)
        n = len(bus.servos)
        sizes = sync_bytes(bus.protocol, n)
        nbytes = sum(sizes[p] for p in packets)
        delays = sum(s.return_delay for s in bus.servos) if "read" in packets else 0.0
        parts[name] = {"servos": n, "bytes": nbytes, "bytes_us": nbytes * 10.0 / bus.baud * 1e6,
                       "return_delays_us": delays * 1e6}
    total = sum(p["bytes_us"] + p["return_delays_us"] for p in parts.values())
    return {"bytes_per_tick": sum(p["bytes"] for p in parts.values()), "wire_us_per_tick": round(total, 1),
            "wire_limit_hz": round(1e6 / total, 1),
            "parts": {k: {kk: round(vv, 1) for kk, vv in v.items()} for k, v in parts.items()}}


class Marks:
    """Perf-counter marks taken inside one tick by wrapping the pipeline's own objects (nothing in it changes)."""

    def __init__(self):
        self.rows, self.cur = [], {}

    def wrap(self, f, start: str, end: str, after=None):
        def timed(*a, **k):
            self.cur[start] = time.perf_counter()
            out = f(*a, **k)
            self.cur[end] = time.perf_counter()
            if after is not None:
                self.cur[after[0]] = after[1]()
            return out
        return timed

    def end_tick(self, frame) -> None:      # the last sink: the tick is done
        self.cur["end"] = time.perf_counter()
        self.rows.append(self.cur)
        self.cur = {}


def one_run(ticks: int, record: bool, out: Path, flat_out: bool = False) -> dict:
    puppet, robot = load_profile(PUPPET), load_profile(ROBOT)
    pt, rt = simulated_twin(puppet, wire_timing=True), simulated_twin(robot, wire_timing=True)
    for bus in sim_buses(pt) + sim_buses(rt):
        for s in bus.servos:
            s.set("Return_Delay_Time", 0)
    limit = wire_limit(pt, rt)
    (body_sim,) = sim_buses(rt)
    # flat out: a schedule at twice the wire limit, so every tick starts late and the loop runs as fast as it can
    # (the late slots are dropped; ``ticks`` is then the slots scheduled, and the ticks run are reported)
    hz = 2 * limit["wire_limit_hz"] if flat_out else robot.rate_hz
    m = Marks()
    with Hardware(pt) as arm, Hardware(rt) as body:
        arm.check()
        arm.disable()
        rec = McapRecorder(out, metadata={"job": "benchmark"}) if record else None
        try:
            read = rec.reader("puppet", arm, puppet) if rec else arm.read
            source = PuppetSource(m.wrap(read, "read0", "read1"), puppet, robot, SimHand(pt))
            if rec:
                source = rec.clocked(source)
            timed_source = m.wrap(source, "tick0", "retarget1")
            # the supervisor calls these on the group: goal written, and the pose read back
            body.write = m.wrap(body.write, "write0", "write1", after=("on_wire", lambda: body_sim.wire.free_at))
            body.read = m.wrap(body.read, "back0", "back1")
            sinks = [rec.sink("humanoid", [a.name for a in robot.actuators], kind="goals")] if rec else []
            run = drive(body, timed_source, rate_hz=hz, duration=ticks / hz, sinks=[*sinks, m.end_tick],
                        policy=robot.safety, say=rec.say if rec else None)
        finally:
            if rec:
                rec.close()
    rows = [r for r in m.rows if {"tick0", "read0", "write1", "back1"} <= r.keys()]
    col = {k: np.array([r[k] for r in rows]) for k in ("tick0", "read0", "read1", "retarget1", "write0", "write1",
                                                       "on_wire", "back0", "back1", "end")}
    us = lambda a: a * 1e6  # noqa: E731
    parts = {"read_puppet": col["read1"] - col["read0"], "retarget": col["retarget1"] - col["read1"],
             "supervise+write": col["write1"] - col["retarget1"], "read_back": col["back1"] - col["back0"],
             "rest (supervisor's polls of temperature/voltage/torque, sinks, loop)": (col["end"] - col["tick0"]) - (
                 col["write1"] - col["tick0"]) - (col["back1"] - col["back0"])}
    work = col["end"] - col["tick0"]
    lat, lat_wire = col["write1"] - col["read0"], col["on_wire"] - col["read0"]
    pct = lambda a: {"p50_us": round(float(np.median(us(a))), 1),  # noqa: E731
                     "p99_us": round(float(np.percentile(us(a), 99)), 1)}
    return {"mcap_recorder": record, "flat_out": flat_out, "ticks": run.stats.ticks, "target_hz": hz,
            "achieved_hz": round(run.stats.rate_hz, 1), "late_ticks_dropped": run.stats.overruns,
            "safe_state_ok": run.supervisor["safe_state_ok"], "wire": limit,
            "latency_read_to_goal_written": pct(lat), "latency_read_to_goal_at_servos": pct(lat_wire),
            "tick_work": {**pct(work), "mean_us": round(float(us(work).mean()), 1)},
            "tick_parts_mean_us": {k: round(float(us(v).mean()), 1) for k, v in parts.items()},
            "tick_parts_p50_us": {k: round(float(np.median(us(v))), 1) for k, v in parts.items()}}


def factory_wire_limit() -> dict:
    """The wire limit with the servos' factory return delays (computed only: see the module's text)."""
    return wire_limit(simulated_twin(load_profile(PUPPET), wire_timing=True),
                      simulated_twin(load_profile(ROBOT), wire_timing=True))


def main():
    ticks = int(sys.argv[sys.argv.index("--ticks") + 1]) if "--ticks" in sys.argv else 500
    load_start = os.getloadavg()
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        # alternated, so the runs with and without the recorder see the same load on a shared machine
        runs = [one_run(ticks, record, Path(tmp) / f"run{k}.mcap") for k, record in enumerate((False, True) * 2)]
        # flat out about one tick in four slots starts (the rest are dropped late): 4x the slots, about as many ticks
        fast = [one_run(4 * ticks, record, Path(tmp) / f"fast{k}.mcap", flat_out=True)
                for k, record in enumerate((False, True))]
    wire = [r.pop("wire") for r in runs + fast][0]     # the same for every run
    plain = [r for r in runs if not r["mcap_recorder"]]
    recd = [r for r in runs if r["mcap_recorder"]]
    over = {stat: round(float(np.mean([r["tick_work"][stat] for r in recd])
                              - np.mean([r["tick_work"][stat] for r in plain])), 1) for stat in ("mean_us", "p50_us")}
    print(json.dumps({"benchmark": "loop", "pipeline": "retarget.drive.drive(PuppetSource) puppet -> humanoid, "
                      "supervised, wire timing at 1 Mbaud, return delay 0", "ticks_per_run": ticks,
                      "wire": wire, "wire_with_factory_return_delays": factory_wire_limit(),
                      "achieved_hz_without_recorder": [r["achieved_hz"] for r in plain],
                      "achieved_hz_with_recorder": [r["achieved_hz"] for r in recd],
                      "flat_out_hz": {"without_recorder": fast[0]["achieved_hz"], "with_recorder": fast[1]["achieved_hz"]},
                      "mcap_overhead_us_per_tick": over,
                      "baseline": "the same run without the MCAP recorder, alternated with it",
                      "runs": runs + fast, "seconds": round(time.perf_counter() - t0, 1),
                      "machine": {**machine(), "load_average_start": [round(x, 2) for x in load_start],
                                  "load_average_end": [round(x, 2) for x in os.getloadavg()]}}, indent=1))


if __name__ == "__main__":
    main()
