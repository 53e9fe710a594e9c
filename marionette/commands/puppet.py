"""`marionette puppet`: read a puppet arm's encoders (torque off), retarget onto the humanoid, drive its servos."""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Optional

import numpy as np
import typer

from robot.hardware import Hardware
from retarget.loop import ActuatorSource, ActuatorStage, Frame, Loop, MotorSink, Recorder, RetargetStage
from retarget.retarget import Retargeter
from rig.bvh import write_bvh
from robot.profile import load_profile

PROFILES = Path(__file__).resolve().parents[2] / "profiles"


def register(app: typer.Typer) -> None:
    app.command("puppet")(puppet)


class SimHand:
    """Stands in for the person at a simulated puppet: moves each servo's horn by hand along a slow wave.

    Only used when the puppet's bus is a ``sim://`` URL; on real hardware a person moves the arm."""

    def __init__(self, profile, motion_scale: float = 1.0):
        import drivers.sim as sim

        self.servos = []
        for a in profile.actuators:
            spec = profile.buses[a.bus]
            if not spec.port.startswith("sim://"):
                continue
            lo, hi = max(a.lower, -1.2), min(a.upper, 1.2)
            mid, amp = 0.5 * (lo + hi), 0.45 * (hi - lo) * motion_scale
            self.servos.append((sim.bus_for_url(spec.port).servo(a.id), mid, amp, 0.3 + 0.1 * len(self.servos)))

    def __call__(self, t: float) -> None:
        for servo, mid, amp, hz in self.servos:
            servo.move_by_hand(mid + amp * math.sin(2 * math.pi * hz * t))


def puppet(source: Path = typer.Option(PROFILES / "sim_puppet_arm.toml", "--source", help="Puppet profile"),
           target: Path = typer.Option(PROFILES / "sim_humanoid.toml", "--target", help="Humanoid profile"),
           duration: float = typer.Option(5.0, "--duration", min=0.01, help="Seconds to run"),
           rate: Optional[float] = typer.Option(None, "--rate", help="Loop rate, Hz (default: the humanoid's)"),
           record: Optional[Path] = typer.Option(None, "--record", help="Write the retargeted motion as BVH"),
           as_json: bool = typer.Option(False, "--json", help="Print the run summary as JSON")):
    """Capture a puppet arm and drive the humanoid with it, through joint limits and slew limits."""
    src, dst = load_profile(source), load_profile(target)
    if src.kind != "puppet":
        raise typer.BadParameter(f"{source} is a {src.kind} profile, not a puppet", param_hint="--source")
    hz = rate or dst.rate_hz
    with Hardware(src) as puppet_motors, Hardware(dst) as robot:
        for note in puppet_motors.notes + robot.notes:
            print(f"note: {note}", file=sys.stderr)
        puppet_motors.check()
        robot.check()
        puppet_motors.disable()  # a puppet is moved by hand
        robot.enable()
        hand = SimHand(src)
        read_puppet = ActuatorSource(puppet_motors.read, src)

        def source_at(t: float) -> Frame:
            hand(t)  # a simulated person moves the simulated arm; then the encoders are read as on hardware
            return read_puppet(t)

        sink = MotorSink(robot.write)
        rec = Recorder(hz)
        loop = Loop(source_at, [RetargetStage(Retargeter(src.skeleton, dst.skeleton)), ActuatorStage(dst)],
                    [sink, rec], rate_hz=hz)
        stats = loop.run(duration, progress=_progress if sys.stderr.isatty() else None)
        final = robot.read()
    if record is not None:
        write_bvh(rec.clip(), record)
    asked = np.array(sink.asked)
    summary = {"puppet": src.name, "robot": dst.name, **stats.as_dict(),
               "clamped_fraction": round(sink.clamped_fraction, 4),
               "tracking_error_rad": round(float(np.abs(final - np.array(sink.sent)[-1]).max()), 4),
               "driven_actuators": int(np.sum(np.ptp(asked, axis=0) > 1e-6)) if len(asked) else 0,
               "recorded": str(record) if record else None, "safe_state": dst.safe_state}
    print(json.dumps(summary) if as_json else "\n".join(f"{k}: {v}" for k, v in summary.items()))


def _progress(fraction: float) -> None:
    bar = "#" * int(30 * fraction)
    print(f"\r[{bar:<30}] {fraction * 100:5.1f}%", end="" if fraction < 1 else "\n", file=sys.stderr, flush=True)
