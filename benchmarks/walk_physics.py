"""The robot walk in the physics twin: the fastest speed that walks 20 steps without a fall over 5 random start
perturbations, its centre-of-pressure margin, the twin's real-time factor with the bus on top (baseline: the same
drive on the kinematic twin, same clock), placo's walk pattern generator on the exported URDF if it runs, and the
walk's torque estimate against the twin's firmware torques at the fastest rung (``torque_against_twin``).

Everything runs in lockstep on simulated time: the real dynamixel_sdk, the supervisor and the loop on top of the
simulated bus, the servos' firmware and MuJoCo below. Each walk is the ZMP preview-control walk
(``retarget.gait.robot.RobotGait``, generator "zmp"), preceded by 1 s of standing in its first pose; a
perturbation is a random push of the trunk (up to 0.1 m/s horizontally) and random joint offsets (up to 0.02 rad)
as the robot starts. A requested speed the servos cannot carry (speed or torque) is slowed by the walk with a note
before anything is sent: each ladder row gives the requested and the planned (sent) speed, and the fastest is the
fastest *planned* speed that walked 20 steps without a fall in all 5 starts. ``walking_speed_mps``: the trunk's
speed over the ground from the first lift-off to the last landing (``speed_mps_measured`` also counts the standing
before and after); ``cruise_speed_mps``: the soles' median advance per stride over the median stride time, the
start's and stop's strides left out (the walk's steady speed, to set beside the planned one). The physics twin
lets the robot's weight go over its first 0.5 s (a hand setting it down); the centre-of-pressure figures start when
it stands on its own.

Each walk is driven as ``drive --walk`` drives it: with the profile's balance stabiliser (retarget.stabilizer;
``--no-stabilizer`` for the bare walk).

    .venv/bin/python benchmarks/walk_physics.py [--profile P] [--speeds 0.05,0.1,...] [--p-gains profile,3000]
        [--no-stabilizer] [--shaped-swing]
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _common import machine  # noqa: E402

from retarget.drive import AnglesSource, drive  # noqa: E402
from retarget.errors import RetargetError  # noqa: E402
from retarget.gait.robot import RobotGait  # noqa: E402
from retarget.loop import SimulatedClock  # noqa: E402
from retarget.stabilizer import stabilizer_for  # noqa: E402
from robot.export import robot_model  # noqa: E402
from robot.hardware import Hardware  # noqa: E402
from robot.physics_twin import physics_twin  # noqa: E402
from robot.profile import load_profile  # noqa: E402
from robot.twin import simulated_twin  # noqa: E402

STEPS = 20
TRIALS = 5
STAND = 1.0     # s in the walk's first pose before it steps off


def walk_angles(profile, speed: float):
    """(angles (F, A) at the profile's rate with STAND s of standing first, the RobotWalk) for at least 20 steps
    at ``speed`` (the walk's own standing before the first step and after the last comes on top of the steps)."""
    gait = RobotGait(profile)
    rate = profile.rate_hz
    tm = gait.timing(speed=speed)
    stand = 2.0 * float(gait.cfg["stand_time"])
    duration = stand + STEPS * tm.t_step_s + 0.5
    for _ in range(4):
        rw = gait.walk(speed=speed, duration=duration, rate=rate)
        t = rw.result.timing
        if rw.result.plan.steps >= STEPS:
            break
        # slowed for the servos: a slower cadence needs more time for the same steps
        duration = stand + t.t_swing_s + (STEPS - 1) * t.t_step_s + 0.05
    held = np.repeat(rw.angles[:1], int(STAND * rate), axis=0)
    return np.vstack([held, rw.angles]), rw


def trial(profile, angles, *, seed: int | None, physics: bool = True, p_gain: int | None = None,
          walking: tuple | None = None, stabilize: bool = True) -> dict:
    # p_gain None: the profile's own position_p_gain (written at enable by robot.serial_group) or the factory value
    """One drive of ``angles`` through the SDK onto the twin (with MuJoCo under it when ``physics``); ``walking``
    (t0, t1) s after the servos took the robot: the span over which ``walking_speed_mps`` is measured.
    ``stabilize``: with the profile's balance stabiliser, as ``drive --walk`` runs a walk (retarget.stabilizer;
    off where the profile turns it off)."""
    clock = SimulatedClock()
    twin = simulated_twin(profile, clock=clock)
    plant = balance = None
    if physics:
        plant, balance = physics_twin(profile, twin, clock=clock, start=angles[0])   # set down in its first pose
        rng = np.random.default_rng(seed)
        push = np.zeros(2) if seed is None else rng.uniform(-0.1, 0.1, 2)
        jitter = np.zeros(len(plant.qadr)) if seed is None else rng.uniform(-0.02, 0.02, len(plant.qadr))
        kicked = []

        def kick(p):
            if not kicked:
                p.data.qvel[:2] += push
                p.data.qpos[p.qadr] += jitter
                kicked.append(True)
            if balance.fell:
                p.detach()          # the verdict is in; the rest of the walk runs kinematically (cheap)
        plant.observers.insert(0, kick)
    if p_gain is not None:       # as a profile's position_p_gain: written when torque comes on, read back
        twin.actuators = [replace(a, gains={**a.gains, "position_p_gain": int(p_gain)}) for a in twin.actuators]
    track, soles = [], []
    if physics:
        # the trunk's path, for the speed between the first lift-off and the last landing (``walking``)
        plant.observers.append(lambda p: track.append((p.t - p.live_at, *balance.trunk()[0][:2]))
                               if p.live_at is not None and p.steps % 50 == 0 else None)
        # the soles' centres, for the cruise speed (cruise_speed)
        ids = [g for g in range(plant.model.ngeom) if plant.model.geom(g).name.endswith("_sole")]
        plant.observers.append(lambda p: soles.append((p.t, p.data.geom_xpos[ids].copy()))
                               if p.live_at is not None else None)
    hz = profile.rate_hz
    wall = time.perf_counter()
    with Hardware(twin, clock=clock) as hw:
        stab = stabilizer_for(hw, profile, hz) if stabilize else None
        run = drive(hw, AnglesSource(angles, hz), rate_hz=hz, duration=len(angles) / hz, policy=profile.safety,
                    clock=clock, sleep=clock.sleep, stabilize=stab)
    wall = time.perf_counter() - wall
    out = {"wall_s": wall, "simulated_s": clock.t, "ticks": run.stats.ticks, "stabilized": stab is not None}
    if physics:
        out.update(balance.summary(), plant_rtf=plant.real_time_factor)
        if walking is not None and track and not balance.fell:
            tr = np.array(track)
            a, b = walking
            pa = np.array([np.interp(a, tr[:, 0], tr[:, k]) for k in (1, 2)])
            pb = np.array([np.interp(b, tr[:, 0], tr[:, k]) for k in (1, 2)])
            out["walking_speed_mps"] = round(float(np.linalg.norm(pb - pa) / (b - a)), 4)
        if soles and not balance.fell:
            out["cruise_speed_mps"] = cruise_speed(soles)
    return out


def cruise_speed(soles) -> float | None:
    """m/s: the median advance of a sole from one stance to its next over the median time between them, over the
    middle strides (the first and last two of each foot, the walk's start and stop, left out). ``soles``: (t, (2, 3)
    sole centres) samples; a sole stands where it is within 2 mm of its lowest."""
    t = np.array([x[0] for x in soles])
    pos = np.array([x[1] for x in soles])                  # (N, 2, 3), MuJoCo: z up
    adv, dts = [], []
    for k in range(pos.shape[1]):
        down = pos[:, k, 2] < pos[:, k, 2].min() + 0.002
        edges = np.flatnonzero(np.diff(np.concatenate([[0], down.astype(np.int8), [0]])))
        stances = [(a, b) for a, b in zip(edges[::2], edges[1::2]) if b - a >= 5]
        where = [pos[a, k, :2] for a, _ in stances]
        when = [t[a] for a, _ in stances]
        for i in range(2, len(stances) - 2):
            adv.append(float(np.linalg.norm(where[i + 1] - where[i])))
            dts.append(when[i + 1] - when[i])
    if not adv:
        return None
    return round(float(np.median(adv) / np.median(dts)), 4)


def placo_walk(profile, urdf_path: Path, p_gain=None) -> dict:
    """placo's walk pattern generator on the exported URDF, its joint angles then driven in the same twin."""
    try:
        import placo  # noqa: F401
    except ImportError as e:
        return {"ran": False, "why": f"placo is not installed ({e}); pip install -e '.[bench]'"}
    from placo_walk import placo_angles

    try:
        with stdout_to_stderr():     # placo's C++ warnings go to stdout; keep it for the JSON
            angles, info = placo_angles(profile, urdf_path)
    except Exception as e:       # placo's own errors are C++ exceptions with messages; report, do not hide
        return {"ran": False, "why": f"{type(e).__name__}: {e}"}
    stand = np.repeat(angles[:1], int(STAND * profile.rate_hz), axis=0)
    res = trial(profile, np.vstack([stand, angles]), seed=None, p_gain=p_gain)
    return {"ran": True, **info, "fell": res["fell"], "fell_after_s": res["fell_after_s"],
            "distance_m": res["distance_m"], "speed_mps_measured": res["speed_mps"],
            "min_cop_margin_m": res["min_cop_margin_m"]}


@contextmanager
def stdout_to_stderr():
    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)
    try:
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


def ladder_for(profile, speeds, p_gain, stabilize: bool = True) -> dict:
    """Walk 20 steps at each speed (5 perturbed starts each) until one falls; the fastest that never fell."""
    ladder, fastest, margin, planned = [], None, None, set()
    for v in speeds:
        try:
            angles, rw = walk_angles(profile, v)
        except RetargetError as e:
            ladder.append({"speed": v, "refused": str(e)})
            break
        sent = round(rw.result.timing.speed_mps, 4)
        if sent in planned:           # slowed to a walk already tried: the same angles again tell nothing new
            ladder.append({"speed": v, "speed_planned_mps": sent, "same_as_above": True, "notes": rw.notes})
            continue
        planned.add(sent)
        plan = rw.result.plan
        span = (STAND + float(plan.lift[0]), STAND + float(plan.strike[-1]))
        runs = [trial(rw.profile, angles, seed=k, p_gain=p_gain, walking=span, stabilize=stabilize)
                for k in range(TRIALS)]
        falls = sum(r["fell"] for r in runs)
        stood = [r for r in runs if not r["fell"]]
        row = {"speed": v, "speed_planned_mps": sent, "cadence_spm": round(rw.result.timing.cadence_spm, 1),
               "step_m": round(rw.result.timing.step_length_m, 4), "falls": falls,
               "fell_after_s": [r["fell_after_s"] for r in runs if r["fell"]],
               "steps": int(plan.steps),
               "speed_mps_measured": round(float(np.mean([r["speed_mps"] for r in stood])), 4) if stood else None,
               "walking_speed_mps": round(float(np.mean([r["walking_speed_mps"] for r in stood])), 4) if stood
               else None,
               "cruise_speed_mps": round(float(np.mean([r["cruise_speed_mps"] for r in stood
                                                        if r.get("cruise_speed_mps") is not None])), 4)
               if any(r.get("cruise_speed_mps") is not None for r in stood) else None,
               "min_cop_margin_m": min((r["min_cop_margin_m"] for r in stood if r["min_cop_margin_m"] is not None),
                                       default=None),
               "cop_margin_p05_m": min((r["cop_margin_p05_m"] for r in stood if r["cop_margin_p05_m"] is not None),
                                       default=None), "notes": rw.notes}
        ladder.append(row)
        if falls:
            break
        if fastest is None or sent > fastest:
            fastest, margin = sent, row["min_cop_margin_m"]
    return {"p_gain": p_gain or "profile", "fastest_speed_without_fall_mps": fastest,
            "min_cop_margin_m_at_fastest": margin, "ladder": ladder}


def torque_against_twin(profile, speed: float) -> dict:
    """The walk's torque estimate (retarget.gait.servo_torque, what the torque check judges) against the torques the
    twin's firmware gives, per leg pitch and roll servo over one unperturbed walk at ``speed``: the estimate's peak
    N·m and share of what the motor has (at that speed and sense); the twin's 99th percentile N·m and the share of
    the walk its motor spends at its limit (torque-speed line or current limit)."""
    from retarget.gait import zmp_walk
    from retarget.gait.servo_torque import drive_figures, servo_torque

    angles, rw = walk_angles(profile, speed)
    profile = rw.profile              # the [walk.fast] settings where the walk switched to them
    gait = RobotGait(profile)
    hz = profile.rate_hz
    zp = gait.zmp.plan(rw.result.timing, (len(rw.angles) - 1) / hz, hz, **zmp_walk.plan_options(gait))
    need, have, _ = servo_torque(profile, zp, hz)
    clock = SimulatedClock()
    twin = simulated_twin(profile, clock=clock)
    plant, balance = physics_twin(profile, twin, clock=clock, start=angles[0])
    sense = np.sign(plant.scale)
    rec = []
    plant.observers.append(lambda p: rec.append((p.firmware.torque * sense, p.data.qvel[p.dadr].copy()))
                           if p.live_at is not None and p.t - p.live_at > STAND else None)
    with Hardware(twin, clock=clock) as hw:
        drive(hw, AnglesSource(angles, hz), rate_hz=hz, duration=len(angles) / hz, policy=profile.safety,
              clock=clock, sleep=clock.sleep)
    tau = np.array([r[0] for r in rec])
    qd = np.array([r[1] for r in rec])
    fig = drive_figures(profile)
    limit = fig["stall"] * np.clip(1.0 - np.sign(tau) * qd / fig["w0"], 0.0, 1.0)
    out = {"speed_planned_mps": round(rw.result.timing.speed_mps, 4), "fell": balance.fell, "servos": {}}
    for k, a in enumerate(profile.actuators):
        if not a.name.startswith("l_") or a.axis.lstrip("-") not in ("x", "z") or "shoulder" in a.name \
                or "elbow" in a.name:
            continue
        out["servos"][a.name] = {
            "plan_peak_nm": round(float(need[:, k].max()), 2),
            "plan_peak_share": round(float((need[:, k] / np.maximum(have[:, k], 1e-9)).max()), 2),
            "twin_p99_nm": round(float(np.percentile(np.abs(tau[:, k]), 99)), 2),
            "twin_at_limit_share": round(float(np.mean(np.abs(tau[:, k]) >= 0.99 * limit[:, k])), 4)}
    return out


def ideal_servos(profile, angles, force: float | None) -> dict:
    """Baseline: the same angles on the exported MJCF with ideal position servos (stiff, no speed limit, no bus),
    torque capped at ``force`` N·m (None: 50) -- what the walk does when the servos are not the limit."""
    import re

    import mujoco

    from robot.export import export_model

    xml = re.sub(r'kp="[^"]+"', 'kp="300"', export_model(profile, "mjcf"))
    top = 50.0 if force is None else force
    xml = re.sub(r'forcerange="[^"]+"', f'forcerange="{-top} {top}"', xml)
    xml = re.sub(r' actuatorfrcrange="[^"]+"', "", xml)
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    for k, a in enumerate(profile.actuators):
        d.qpos[m.jnt_qposadr[m.joint(a.name).id]] = angles[0][k]
    mujoco.mj_forward(m, d)
    soles = [g for g in range(m.ngeom) if m.geom(g).name.endswith("_sole")]
    d.qpos[2] -= min(d.geom_xpos[g][2] - m.geom_size[g][2] for g in soles)
    x0, fell = d.qpos[:2].copy(), None
    per = int(round(1.0 / (profile.rate_hz * m.opt.timestep)))
    for i in range(len(angles) * per):
        d.ctrl[:] = angles[min(i // per, len(angles) - 1)]
        mujoco.mj_step(m, d)
        if d.xmat[1].reshape(3, 3)[2, 2] < np.cos(1.0) or d.qpos[2] < 0.5 * 0.2:
            fell = round(float(d.time), 2)
            break
    return {"torque_cap_nm": top, "fell": fell is not None, "fell_after_s": fell,
            "distance_m": round(float(np.linalg.norm(d.qpos[:2] - x0)), 4)}


def real_time_factor(profile, p_gain) -> dict:
    """Simulated seconds per wall second of the whole stack (SDK, supervisor, loop, bus, firmware, MuJoCo) holding
    the walk's first pose for 10 s; baseline: the same drive on the kinematic twin."""
    angles, _ = walk_angles(profile, 0.1)
    hold = np.repeat(angles[:1], int(10 * profile.rate_hz), axis=0)
    res = trial(profile, hold, seed=None, p_gain=p_gain)
    base = trial(profile, hold, seed=None, physics=False, p_gain=p_gain)
    return {"twin_with_bus": round(res["simulated_s"] / res["wall_s"], 2), "plant_only": round(res["plant_rtf"], 2),
            "baseline_kinematic_twin_with_bus": round(base["simulated_s"] / base["wall_s"], 2),
            "held_pose_fell": res["fell"]}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--profile", default=str(Path(__file__).resolve().parents[1] / "profiles" / "sim_humanoid.toml"))
    ap.add_argument("--speeds", default="0.04,0.06,0.08,0.1,0.15,0.2,0.25,0.3")
    ap.add_argument("--p-gains", default="profile,3000",
                    help="Position_P_Gain settings to try, written to every servo after enable (profile: what the "
                         "profile states, else the factory value)")
    ap.add_argument("--no-placo", action="store_true")
    ap.add_argument("--no-stabilizer", action="store_true",
                    help="walk the ladder without the balance stabiliser drive --walk runs (retarget.stabilizer)")
    ap.add_argument("--shaped-swing", action="store_true",
                    help="the swing shaped for the servos' torque-speed line (retarget.gait.zmp_walk.SHAPED_SWING)")
    args = ap.parse_args()
    if args.shaped_swing:
        from retarget.gait import zmp_walk
        zmp_walk.SHAPED_SWING = True
    profile = load_profile(args.profile)
    speeds = [float(s) for s in args.speeds.split(",")]
    gains = [None if g in ("profile", "factory") else int(g) for g in args.p_gains.split(",")]
    out = {"profile": profile.name, "steps": STEPS, "trials": TRIALS, "shaped_swing": args.shaped_swing,
           "walk": f"retarget.gait.robot.RobotGait, generator {RobotGait(profile).cfg['generator']!r}",
           "stabilizer": not args.no_stabilizer,
           "configs": [ladder_for(profile, speeds, g, not args.no_stabilizer) for g in gains],
           "real_time_factor": real_time_factor(profile, gains[-1]), "machine": machine()}
    fastest = out["configs"][0]["fastest_speed_without_fall_mps"]
    if fastest is not None:       # at the rung asked for the fastest planned speed (the torque check binds there)
        rung = max((r for r in out["configs"][0]["ladder"] if r.get("speed_planned_mps") == fastest),
                   key=lambda r: r["speed"])
        out["torque_against_twin"] = torque_against_twin(profile, rung["speed"])
    first, _ = walk_angles(profile, speeds[0])
    stall = max(h.effort for h in robot_model(profile).hinges)
    out["baseline_ideal_servos"] = {"speed": speeds[0], "runs": [ideal_servos(profile, first, f)
                                                                  for f in (stall, 2 * stall, None)]}
    if not args.no_placo:
        import tempfile

        from robot.export import export_model

        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "robot.urdf"
            path.write_text(export_model(profile, "urdf"))
            out["placo"] = [dict(placo_walk(profile, path, g), p_gain=g or "profile") for g in gains]
    print(json.dumps(out))


if __name__ == "__main__":
    main()
