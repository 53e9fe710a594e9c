"""`marionette walk` and `marionette motion {run,jump,squat,forearm}`: generated motions written as BVH."""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Optional

import typer

from retarget import RetargetError

motion_app = typer.Typer(no_args_is_help=True, help="Other motions of seed Fig 7.9: run, jump, squat, forearm.")


def register(app: typer.Typer) -> None:
    app.command("walk")(walk_cmd)
    app.add_typer(motion_app, name="motion")


def _check_out(out: Path) -> None:
    if out.suffix.lower() != ".bvh":
        raise RetargetError(f"--out must be a .bvh file, got {str(out)!r}")
    if not out.parent.exists():
        raise RetargetError(f"--out: no such directory {str(out.parent)!r}")


def _skeleton(height: Optional[float]):
    from rig import humanoid

    if height is not None and not (0.2 <= height <= 3.0):
        raise RetargetError(f"--height must be a body height in metres (0.2-3.0), got {height}")
    return humanoid(1, 1.75 if height is None else height)


def _points(text: str):
    try:
        pts = [tuple(float(v) for v in p.split(",")) for p in text.replace(";", " ").split()]
    except ValueError:
        pts = []
    if len(pts) < 2 or any(len(p) != 2 for p in pts):
        raise RetargetError(f"--waypoints needs two or more 'x,z' ground points in metres, got {text!r}")
    return pts


def _write(clip, out: Path) -> None:
    from rig.bvh import write_bvh

    write_bvh(clip, out)


def walk_cmd(
        speed: Optional[float] = typer.Option(None, "--speed", min=0.001, max=20.0, help="Walking speed, m/s"),
        step_length: Optional[float] = typer.Option(None, "--step-length", min=0.001, max=5.0, help="Step length, m"),
        cadence: Optional[float] = typer.Option(None, "--cadence", min=1.0, max=400.0, help="Step frequency, steps/min"),
        height: Optional[float] = typer.Option(None, "--height", min=0.1, max=5.0,
                                               help="Body height of the built-in H-Anim humanoid, m"),
        profile: Optional[Path] = typer.Option(None, "--profile", help="Robot profile (TOML): walk as that robot"),
        duration: float = typer.Option(..., "--duration", min=0.01, max=3600.0,
                                      help="Length of the walk, s (from standing to standing)"),
        rate: Optional[float] = typer.Option(None, "--rate", min=1.0, max=1000.0,
                                               help="Frames per second (default 100, or the profile's)"),
        t_ds: Optional[float] = typer.Option(None, "--t-ds", min=0.0, max=10.0, help="Override one double-support period, s"),
        heading: float = typer.Option(0.0, "--heading", help="Walking direction, degrees about +Y from +Z"),
        turn_radius: Optional[float] = typer.Option(None, "--turn-radius",
                                                    help="Walk a circle of this radius, m (negative turns right)"),
        waypoints: Optional[str] = typer.Option(None, "--waypoints",
                                                help="Walk a Cardinal spline through ground points 'x,z x,z ...' (m)"),
        out: Path = typer.Option(..., "--out", help="Output .bvh (H-Anim joint names)"),
        plot: Optional[Path] = typer.Option(None, "--plot", help="Also plot the curves (Figs 7.5, 7.7, 7.8) to a PNG"),
        as_json: bool = typer.Option(False, "--json", help="Print the gait summary as JSON")):
    """Generate a walk from locomotion parameters (seed 7.4): give at most one of speed, step length, cadence."""
    from retarget.gait import Path as GaitPath
    from retarget.gait.checks import walk_summary

    _check_out(out)
    if plot is not None and plot.suffix.lower() not in (".png", ".pdf", ".svg"):
        raise RetargetError(f"--plot must be a .png, .pdf or .svg file, got {str(plot)!r}")
    asked = (("--speed", speed), ("--step-length", step_length), ("--cadence", cadence))
    given = [n for n, v in asked if v is not None]
    if len(given) > 1:
        raise RetargetError(f"give one of --speed, --step-length or --cadence, not {' and '.join(given)}")
    if height is not None and profile is not None:
        raise RetargetError("give --height or --profile, not both (a profile has its own body)")
    if waypoints is not None and turn_radius is not None:
        raise RetargetError("give --waypoints or --turn-radius, not both")
    if waypoints is not None:
        path = GaitPath.through(_points(waypoints))
    elif turn_radius is not None:
        path = GaitPath.arc(turn_radius, math.radians(heading))
    else:
        path = GaitPath.straight(math.radians(heading))
    if profile is not None:
        from robot.profile import load_profile
        from retarget.gait.robot import RobotGait

        gait = RobotGait(load_profile(profile))
        rw = gait.walk(speed=speed, step_length=step_length, cadence=cadence, t_ds=t_ds, duration=duration,
                       rate=rate, path=path)
        result = rw.result
        summary = walk_summary(result, min_zmp_margin=rw.min_zmp_margin)
        summary.update(profile=gait.profile.name, min_com_margin_m=round(rw.balance["min_com_margin"], 5),
                       worst_limit_margin_rad=round(rw.worst_position[1], 5),
                       worst_limit_actuator=rw.worst_position[0],
                       peak_velocity_ratio=round(rw.worst_velocity[1], 4), notes=rw.notes)
    else:
        from retarget.gait.walk import walk

        result = walk(skeleton=_skeleton(height), speed=speed, step_length=step_length, cadence=cadence, t_ds=t_ds,
                      duration=duration, rate=100.0 if rate is None else rate, path=path)
        summary = walk_summary(result)
    _write(result.clip, out)
    if plot is not None:
        from retarget.gait.plots import plot_walk

        plot_walk(result, plot)
    if as_json:
        print(json.dumps(summary))
    else:
        print(f"wrote {out}: {result.clip.frames} frames at {result.clip.rate:g} Hz, "
              f"{summary['cadence_spm']:.0f} steps/min, {summary['step_length_m']:.3f} m steps, "
              f"{summary['speed_mps']:.2f} m/s, stance slip {summary['max_stance_foot_slip_m'] * 1000:.3f} mm, "
              f"worst ZMP margin {summary['min_zmp_margin_m']:.3f} m")


def _motion_summary(clip, kind: str) -> dict:
    sites = clip.site_positions()
    pos = clip.positions()
    return {"motion": kind, "frames": clip.frames, "rate_hz": clip.rate, "duration_s": round(clip.duration, 4),
            "root_height_min_m": round(float(pos[:, 0, 1].min()), 4),
            "root_height_max_m": round(float(pos[:, 0, 1].max()), 4),
            "lowest_foot_point_m": round(float(sites[:, :, 1].min()), 5)}


def _finish(clip, kind, out, as_json):
    _write(clip, out)
    s = _motion_summary(clip, kind)
    print(json.dumps(s) if as_json else f"wrote {out}: {kind}, {clip.frames} frames at {clip.rate:g} Hz")


@motion_app.command("run")
def run_cmd(speed: Optional[float] = typer.Option(None, "--speed", help="Running speed, m/s (default 3 for 1.75 m)"),
            cadence: Optional[float] = typer.Option(None, "--cadence", min=1.0, max=400.0, help="Steps/min"),
            height: Optional[float] = typer.Option(None, "--height", min=0.1, max=5.0, help="Body height, m"),
            duration: float = typer.Option(6.0, "--duration", min=0.01, max=3600.0, help="s, from standing to standing"),
            rate: float = typer.Option(100.0, "--rate", min=1.0, max=1000.0, help="Frames per second"),
            out: Path = typer.Option(..., "--out", help="Output .bvh"),
            plot: Optional[Path] = typer.Option(None, "--plot", help="Also plot the curves to a PNG"),
            as_json: bool = typer.Option(False, "--json", help="Print a summary as JSON")):
    """Run with a flight phase between steps."""
    from retarget.gait.motions import run

    _check_out(out)
    r = run(skeleton=_skeleton(height), speed=speed, cadence=cadence, duration=duration, rate=rate)
    if plot is not None:
        from retarget.gait.plots import plot_walk

        plot_walk(r, plot, title=f"run: {r.timing.cadence_spm:.0f} steps/min, {r.timing.speed_mps:.2f} m/s")
    s = _motion_summary(r.clip, "run")
    s.update(cadence_spm=round(r.timing.cadence_spm, 3), speed_mps=round(r.timing.speed_mps, 4),
             flight_s=round(-r.timing.t_ds_s, 4))
    _write(r.clip, out)
    print(json.dumps(s) if as_json else f"wrote {out}: run, {r.clip.frames} frames, flight {-r.timing.t_ds_s:.3f} s")


@motion_app.command("jump")
def jump_cmd(jump_height: Optional[float] = typer.Option(None, "--jump-height", help="Rise of the body in flight, m"),
             crouch: float = typer.Option(0.2, "--crouch", help="Crouch depth, share of the leg length"),
             height: Optional[float] = typer.Option(None, "--height", min=0.1, max=5.0, help="Body height, m"),
             rate: float = typer.Option(100.0, "--rate", min=1.0, max=1000.0, help="Frames per second"),
             out: Path = typer.Option(..., "--out", help="Output .bvh"),
             as_json: bool = typer.Option(False, "--json", help="Print a summary as JSON")):
    """A standing vertical jump: crouch, push off, ballistic flight, land."""
    from retarget.gait.motions import jump

    _check_out(out)
    _finish(jump(skeleton=_skeleton(height), jump_height=jump_height, crouch=crouch, rate=rate), "jump", out, as_json)


@motion_app.command("squat")
def squat_cmd(depth: float = typer.Option(0.25, "--depth", help="How far the pelvis sinks, share of leg length"),
              reps: int = typer.Option(2, "--reps", min=1, max=1000, help="Repetitions"),
              period: float = typer.Option(2.5, "--period", min=0.1, max=60.0, help="Seconds per squat"),
              height: Optional[float] = typer.Option(None, "--height", min=0.1, max=5.0, help="Body height, m"),
              rate: float = typer.Option(100.0, "--rate", min=1.0, max=1000.0, help="Frames per second"),
              out: Path = typer.Option(..., "--out", help="Output .bvh"),
              as_json: bool = typer.Option(False, "--json", help="Print a summary as JSON")):
    """Squats with the feet flat."""
    from retarget.gait.motions import squat

    _check_out(out)
    _finish(squat(skeleton=_skeleton(height), depth=depth, reps=reps, period=period, rate=rate), "squat", out,
            as_json)


@motion_app.command("forearm")
def forearm_cmd(side: str = typer.Option("r", "--side", help="l, r or both"),
                reps: int = typer.Option(3, "--reps", help="Repetitions"),
                period: float = typer.Option(1.6, "--period", help="Seconds per repetition"),
                tension: float = typer.Option(0.0, "--tension", help="Cardinal spline tension of the wrist path"),
                height: Optional[float] = typer.Option(None, "--height", min=0.1, max=5.0, help="Body height, m"),
                rate: float = typer.Option(100.0, "--rate", min=1.0, max=1000.0, help="Frames per second"),
                out: Path = typer.Option(..., "--out", help="Output .bvh"),
                as_json: bool = typer.Option(False, "--json", help="Print a summary as JSON")):
    """Forearm motion: the wrist along a Cardinal spline, shoulder and elbow from the arm's IK."""
    from retarget.gait.motions import forearm

    _check_out(out)
    _finish(forearm(skeleton=_skeleton(height), side=side, reps=reps, period=period, tension=tension, rate=rate),
            "forearm", out, as_json)
