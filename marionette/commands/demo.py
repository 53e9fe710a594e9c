"""`marionette demo`: the whole toolkit on simulated servos, no hardware needed.

A 20-servo humanoid (simulated Dynamixel XL430, driven through the real dynamixel_sdk) walks a generated gait
while a simulated person moves a 6-servo puppet arm (simulated Feetech STS3215, torque off, read through the real
scservo_sdk); the puppet's arm motion is retargeted onto the humanoid's left arm. Every goal passes the profile's
joint and slew limits; the servos' present positions are read back each tick. Then the recorded motion is rendered
headless to a GIF and the gait curves are plotted.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import typer

from rig.bvh import write_bvh
from robot.profile import load_profile
from robot.actuation import actuator_clip
from retarget.gait.checks import walk_summary
from retarget.gait.plots import plot_walk
from retarget.gait.robot import RobotGait
from robot.hardware import Hardware
from retarget.loop import ActuatorSource, ActuatorStage, Frame, Loop, MotorSink, RetargetStage
from retarget.retarget import Retargeter

from .puppet import PROFILES, SimHand, _progress


def register(app: typer.Typer) -> None:
    app.command("demo")(demo)


def _say(msg: str) -> None:
    print(msg, flush=True)


def demo(out: Path = typer.Option(Path("out"), "--out", help="Folder for the files the demo writes"),
         duration: float = typer.Option(6.0, "--duration", min=3.0, help="Seconds of walking (at least 3)"),
         render: bool = typer.Option(True, "--render/--no-render", help="Render the GIF preview"),
         as_json: bool = typer.Option(False, "--json", help="Print only the summary, as JSON")):
    """Walk the simulated humanoid while a simulated puppet arm drives its left arm; write BVH, plot and GIF."""
    say = (lambda m: None) if as_json else _say
    out.mkdir(parents=True, exist_ok=True)
    hum, pup = load_profile(PROFILES / "sim_humanoid.toml"), load_profile(PROFILES / "sim_puppet_arm.toml")
    s = hum.skeleton.rest_pose_summary()
    say(f"1/5 body: {hum.name}, {len(hum.actuators)} servos, {s['height_m']} m tall, leg {s['leg_length_m']} m")

    gait = RobotGait(hum)
    rw = gait.walk(duration=duration, rate=hum.rate_hz)
    gsum = walk_summary(rw.result, min_zmp_margin=rw.min_zmp_margin)
    plot_walk(rw.result, out / "gait.png")
    write_bvh(rw.clip, out / "walk_generated.bvh")
    say(f"2/5 gait: {gsum['cadence_spm']:.0f} steps/min, {gsum['step_length_m'] * 100:.1f} cm steps, "
        f"{gsum['speed_mps']:.3f} m/s, stance slip {gsum['max_stance_foot_slip_m'] * 1e3:.3f} mm, "
        f"worst ZMP margin {gsum['min_zmp_margin_m'] * 1e3:.1f} mm -> {out / 'gait.png'}")
    for note in rw.notes:
        say(f"    note: {note}")

    arm_joints = {a.joint for a in pup.actuators}
    from_puppet = np.array([a.joint in arm_joints for a in hum.actuators])
    walk_angles = rw.angles
    period = 1.0 / hum.rate_hz

    with Hardware(pup) as puppet, Hardware(hum) as robot:
        found = puppet.check() + robot.check()
        say(f"3/5 buses: {len(found)} servos answered ({hum.buses['body'].port} via dynamixel_sdk, "
            f"{pup.buses['arm'].port} via scservo_sdk)")
        puppet.disable()
        robot.enable()
        _settle(robot, np.where(from_puppet, 0.0, walk_angles[0]), hum.rate_hz)
        hand = SimHand(pup)
        read_puppet = ActuatorSource(puppet.read, pup)
        to_robot = [RetargetStage(Retargeter(pup.skeleton, hum.skeleton)), ActuatorStage(hum)]
        present = []

        def source(t: float) -> Frame:
            hand(t)
            frame = read_puppet(t)
            for stage in to_robot:
                frame = stage(frame)
            k = min(int(round(t / period)), len(walk_angles) - 1)
            return Frame(t, None, np.where(from_puppet, frame.angles, walk_angles[k]))

        sink = MotorSink(robot.write)
        say(f"4/5 driving: legs from the gait, left arm from the puppet, {hum.rate_hz:g} Hz for {duration:g} s")
        stats = Loop(source, [], [sink, lambda f: present.append((f.t, robot.read()))], rate_hz=hum.rate_hz).run(
            duration, progress=_progress if (sys.stderr.isatty() and not as_json) else None)
    sent = np.array(sink.sent)
    times = np.array([t for t, _ in present])
    readings = np.array([a for _, a in present])
    track = np.abs(readings[1:] - sent[:-1])  # each reading against the goal sent one tick before
    # what the servos did, on an even time grid (a late tick drops a sample), carried by the gait's pelvis path
    grid = np.arange(0.0, times[-1] + 1e-9, period)
    even = np.stack([np.interp(grid, times, readings[:, k]) for k in range(readings.shape[1])], axis=1)
    servo_clip = actuator_clip(hum, even, hum.rate_hz, rw.clip.sample(grid).root_position)
    write_bvh(servo_clip, out / "demo_servos.bvh")
    summary = {"gait": gsum, "loop": stats.as_dict(), "clamped_fraction": round(sink.clamped_fraction, 4),
               "tracking_error_rad": {"median": round(float(np.median(track)), 4),
                                      "p99": round(float(np.percentile(track, 99)), 4)},
               "safe_state": hum.safe_state, "files": [str(out / "gait.png"), str(out / "walk_generated.bvh"),
                                                      str(out / "demo_servos.bvh")]}
    say(f"    loop {stats.rate_hz:.1f} Hz (p99 period {stats.period_p99_ms:.1f} ms, {stats.overruns} late ticks), "
        f"tracking error median {summary['tracking_error_rad']['median']:.4f} rad; servos left {hum.safe_state}")
    if render:
        from .view import render_file

        preview = servo_clip.resample(20.0)
        write_bvh(preview, out / "demo_preview.bvh")
        say("5/5 rendering the servos' recorded motion (headless EGL)")
        say("    " + render_file(str(out / "demo_preview.bvh"), str(out / "demo.gif"), size="480x360",
                                layers="skin,skeleton,trajectories", fps=20.0))
        summary["files"].append(str(out / "demo.gif"))
    else:
        say("5/5 rendering skipped (--no-render)")
    if as_json:
        print(json.dumps(summary))
    else:
        say("wrote " + ", ".join(summary["files"]))


def _settle(robot: Hardware, pose: np.ndarray, rate_hz: float, seconds: float = 1.5) -> None:
    """Walk the servos to the first pose at the slew limit, so the loop starts from where the gait starts."""
    import time

    goal = np.clip(pose, robot.lower, robot.upper)
    for _ in range(int(seconds * rate_hz)):
        time.sleep(1.0 / rate_hz)
        if np.allclose(robot.write(goal, clamp=True), goal, atol=1e-4):
            return
