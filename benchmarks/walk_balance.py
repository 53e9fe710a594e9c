"""The balance stabiliser (retarget.stabilizer) in the physics twin: the robot walk's centre-of-pressure margin with
it and, as the baseline in the same run, without it; and what its torque read costs on the wire.

Each row is benchmarks/walk_physics.py's measure, unchanged: 20 steps at the asked speed (slowed by the walk for
the servos, with its note), 5 random start perturbations, everything through the real dynamixel_sdk onto the
simulated bus, the servos' firmware and MuJoCo, in lockstep on simulated time. ``min_cop_margin_m`` is the least
over the 5 runs, ``cop_margin_p05_m`` the least 5th percentile, ``falls`` how many fell.

Wire: the bytes each tick puts on the simulated wire (both directions, counted at the port; the supervisor's
health polls included) with and without the stabiliser's one extra sync read (ankle rolls and knees), and the
wire-limited loop rate at the bus's baud (10 bits a byte, return delay 0: REFERENCE.md "The wire limit"), against
the profile's rate.

    .venv/bin/python benchmarks/walk_balance.py [--profile P] [--speeds 0.1,0.2] [--trials 5]
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import walk_physics  # noqa: E402
from _common import machine  # noqa: E402

from drivers.sim import protocol_sim  # noqa: E402
from retarget.stabilizer import Settings  # noqa: E402
from robot.profile import load_profile  # noqa: E402

WIRE = {"bytes": 0}


def _count_wire():
    """Count every byte written to and read from the simulated port (the SDK's requests and the servos' replies)."""
    write, read = protocol_sim.Serial.write, protocol_sim.Serial.read_within

    def counted_write(self, data):
        WIRE["bytes"] += len(data)
        return write(self, data)

    def counted_read(self, size, timeout):
        out = read(self, size, timeout)
        WIRE["bytes"] += len(out)
        return out

    protocol_sim.Serial.write, protocol_sim.Serial.read_within = counted_write, counted_read


def trials(angles, rw, stabilized: bool, n: int) -> dict:
    """walk_physics.trial's 5 perturbed starts, with the stabiliser (its default, as drive --walk) or without."""
    WIRE["bytes"] = 0
    plan = rw.result.plan
    span = (walk_physics.STAND + float(plan.lift[0]), walk_physics.STAND + float(plan.strike[-1]))
    runs = [walk_physics.trial(rw.profile, angles, seed=k, walking=span, stabilize=stabilized) for k in range(n)]
    ticks = [r["ticks"] for r in runs]
    stood = [r for r in runs if not r["fell"]]
    return {"falls": sum(r["fell"] for r in runs),
            "min_cop_margin_m": min((r["min_cop_margin_m"] for r in stood), default=None),
            "cop_margin_p05_m": min((r["cop_margin_p05_m"] for r in stood), default=None),
            "min_cop_margin_m_each": [r["min_cop_margin_m"] for r in runs],
            "walking_speed_mps": round(float(np.mean([r["walking_speed_mps"] for r in stood])), 4) if stood else None,
            "wire_bytes_per_tick": round(WIRE["bytes"] / max(1, sum(ticks)), 1)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--profile", default=str(Path(__file__).resolve().parents[1] / "profiles" / "sim_humanoid.toml"))
    ap.add_argument("--speeds", default="0.1,0.2")
    ap.add_argument("--trials", type=int, default=walk_physics.TRIALS)
    args = ap.parse_args()
    profile = load_profile(args.profile)
    _count_wire()
    baud = max(spec.baud for spec in profile.buses.values())
    rows = []
    for v in (float(s) for s in args.speeds.split(",")):
        angles, rw = walk_physics.walk_angles(profile, v)
        row = {"speed": v, "speed_planned_mps": round(rw.result.timing.speed_mps, 4),
               "steps": int(rw.result.plan.steps),
               "baseline_without": trials(angles, rw, False, args.trials),
               "stabilized": trials(angles, rw, True, args.trials)}
        for key in ("baseline_without", "stabilized"):
            row[key]["wire_limited_rate_hz"] = round(baud / 10 / row[key]["wire_bytes_per_tick"], 1)
        rows.append(row)
    s = Settings.of(profile)
    print(json.dumps({"profile": profile.name, "steps": walk_physics.STEPS, "trials": args.trials,
                      "stabilizer": {"enabled_in_profile": s.enabled, "gain_rad_per_m": s.gain, "time_s": s.time,
                                     "limit_rad": s.limit, "knee_share": s.knee},
                      "rate_hz": profile.rate_hz, "baud": baud, "rows": rows, "machine": machine()}))


if __name__ == "__main__":
    main()
