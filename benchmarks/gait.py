"""Walk generation time: 10 s of walk at 100 Hz (1001 frames) on the 1.75 m H-Anim humanoid, IK included.

Goal: at most 20 ms (wall, best of 30: the VM is shared, the best run is the one nobody else interrupted; the
best CPU time of the same runs is printed beside it). Measured in the same run, as baselines: the IK alone
(retarget.ik.Limb.solve for both legs on the same 1001 targets, stance with orientation and swing position-only,
with knee references, as the generator calls it), and the per-frame approach the batch design replaces
(Limb.solve called once per frame for 100 frames, scaled to 1001).
Also: a robot walk on profiles/sim_humanoid.toml with its balance search (several generations).
Run: .venv/bin/python benchmarks/gait.py
"""
from __future__ import annotations

import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))


from _common import best_of, machine  # noqa: E402
from rig import humanoid  # noqa: E402
from robot.profile import load_profile  # noqa: E402
from retarget.gait import Walker, timing  # noqa: E402
from retarget.gait.phases import SWING  # noqa: E402
from retarget.gait.robot import RobotGait  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main() -> None:
    sk = humanoid(1, 1.75)
    walker = Walker(sk)
    tm = timing(1.75, cadence=110)
    walker.walk(tm, 10.0, 100.0)  # warm caches
    t_walk, cpu_walk = float("inf"), float("inf")
    for _ in range(30):  # best of many: the VM is shared
        w0, c0 = time.perf_counter(), time.process_time()
        walker.walk(tm, 10.0, 100.0)
        t_walk, cpu_walk = min(t_walk, time.perf_counter() - w0), min(cpu_walk, time.process_time() - c0)

    res = walker.walk(tm, 10.0, 100.0)
    targets = {}
    for leg, side in ((0, "l"), (1, "r")):
        targets[leg] = (res.curves[f"{side}_ankle"], res.curves[f"{side}_state"] == SWING)
    world = res.clip.world()
    base = world[:, sk.index("sacroiliac")]
    rot = world[:, [sk.index("l_talocrural"), sk.index("r_talocrural")], :3, :3]
    knee = world[:, [sk.index("l_knee"), sk.index("r_knee")]][:, :, :3, 3] + [0.0, 0.0, 0.3]  # knees forward

    def ik_only():
        for leg in (0, 1):
            a, sw = targets[leg]
            limb = walker.limbs[leg]
            limb.solve(a[~sw], rot[~sw, leg], base=base[~sw], reference=knee[~sw, leg])
            limb.solve(a[sw], base=base[sw], reference=knee[sw, leg])

    t_ik = best_of(ik_only, repeat=30)

    def per_frame():
        for k in range(100):
            for leg in (0, 1):
                walker.limbs[leg].solve(targets[leg][0][k], rot[k, leg], base=base[k])

    t_loop = best_of(per_frame, repeat=3) * 1001 / 100

    gait = RobotGait(load_profile(os.path.join(ROOT, "profiles", "sim_humanoid.toml")))
    t_robot = best_of(lambda: gait.walk(duration=10.0), repeat=2)
    print(json.dumps({
        "benchmark": "gait", "walk": "10 s at 100 Hz, 1001 frames, H-Anim LOA1 1.75 m, 110 steps/min",
        "walk_ms": round(t_walk * 1e3, 2), "goal_ms": 20.0, "meets_goal": t_walk <= 0.020,
        "walk_cpu_ms": round(cpu_walk * 1e3, 2),
        "baseline_ik_only_ms": round(t_ik * 1e3, 2),
        "ik_share": round(t_ik / t_walk, 3),
        "baseline_per_frame_ik_ms": round(t_loop * 1e3, 1),
        "speedup_vs_per_frame_ik": round(t_loop / t_walk, 1),
        "robot_walk_with_balance_search_ms": round(t_robot * 1e3, 1),
        "machine": machine()}, indent=1))


if __name__ == "__main__":
    main()
