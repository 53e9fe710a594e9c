"""`marionette drive PROFILE`: one robot, one source (a generated walk, a clip, a puppet, a recording's goals),
supervised, optionally recorded to MCAP; `--sim` runs the same profile on its simulated twin."""
from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path
from typing import List, Optional

import typer

from marionette.paths import output, readable

from . import _net as net


def register(app: typer.Typer) -> None:
    app.command("drive")(drive_cmd)


def _status(s: dict) -> None:
    faults = ", ".join(f"{k} {v}" for k, v in s["faults"].items()) or "none"
    temp = "" if not math.isfinite(s["temperature_c"]) else f"  hottest {s['temperature_c']:.0f} C"
    print(f"\r t {s['t']:6.1f} s  ticks {s['ticks']:6d}  tracking {s['tracking_error_rad']:.3f} rad{temp}  "
          f"faults: {faults}   ", end="", file=sys.stderr, flush=True)


def drive_cmd(profile: Optional[Path] = typer.Argument(None, help="Robot profile (TOML; none with --puppet "
                                                                   "--publish: a capture machine)"),
              walk: bool = typer.Option(False, "--walk", help="Source: a generated walk (see `marionette walk`)"),
              clip: Optional[Path] = typer.Option(None, "--clip", help="Source: a motion file (.bvh), retargeted"),
              puppet: Optional[Path] = typer.Option(None, "--puppet", help="Source: a puppet profile, live"),
              replay: Optional[Path] = typer.Option(None, "--replay", help="Source: the goals of a recording (.mcap)"),
              speed: Optional[float] = typer.Option(None, "--speed", min=0.001, max=5.0, help="Walk speed, m/s"),
              step_length: Optional[float] = typer.Option(None, "--step-length", min=0.001, max=2.0,
                                                          help="Walk step length, m"),
              cadence: Optional[float] = typer.Option(None, "--cadence", min=1.0, max=400.0,
                                                      help="Walk cadence, steps/min"),
              turn_radius: Optional[float] = typer.Option(None, "--turn-radius", help="Walk on a circle, m"),
              sim: bool = typer.Option(False, "--sim", help="Run on the profile's simulated twin"),
              physics: bool = typer.Option(False, "--physics", help="With --sim: MuJoCo under the simulated servos "
                                           "(falls, distance, speed, centre-of-pressure margin in the summary)"),
              lockstep: bool = typer.Option(False, "--lockstep", help="With --sim: run on simulated time, as fast as "
                                            "the computer allows, every tick on schedule (tests, CI, a loaded "
                                            "machine; rates in the summary are simulated)"),
              duration: Optional[float] = typer.Option(None, "--duration", min=0.01, max=86400.0,
                                                       help="Seconds (default: the source's length; a puppet 10)"),
              rate: Optional[float] = typer.Option(None, "--rate", min=1.0, max=2000.0,
                                                   help="Loop rate, Hz (default: the profile's)"),
              record: Optional[Path] = typer.Option(None, "--record", help="Record the run to MCAP (.mcap; opens in "
                                                                           "Foxglove)"),
              as_json: bool = typer.Option(False, "--json", help="End with the run's summary as one JSON object"),
              publish: Optional[str] = typer.Option(None, "--publish", help="Zenoh key to publish on: the --puppet's "
                                                    "joints (no robot PROFILE), or with --subscribe the robot's "
                                                    "present pose"),
              subscribe: Optional[str] = typer.Option(None, "--subscribe", help="Source: joint samples on this "
                                                      "Zenoh key (a puppet's joints, or commands for this robot)"),
              connect: Optional[List[str]] = net.connect_opt(), listen: Optional[List[str]] = net.listen_opt(),
              zenoh_config: Optional[Path] = net.config_opt(), scout: bool = net.scout_opt(),
              allow: Optional[List[str]] = net.allow_opt(), wait: float = net.wait_opt(),
              name: Optional[str] = typer.Option(None, "--id", help="Publisher name with --publish (default: the "
                                                 "profile's name); robots --allow it")):
    """Drive a robot from one source through the supervisor: ramp-in, limits, watchdogs, the safe state."""
    if publish is not None or subscribe is not None:
        return _networked(profile, puppet, publish, subscribe, given_others=[n for n, v in (
            ("--walk", walk), ("--clip", clip), ("--replay", replay), ("--record", record), ("--lockstep", lockstep),
            ("--physics", physics)) if v], sim=sim,
            duration=duration, rate=rate, as_json=as_json, zs=net.settings(connect, listen, zenoh_config, scout),
            allow=allow, wait=wait, name=name)
    if profile is None:
        raise typer.BadParameter("give a robot PROFILE (only --puppet with --publish runs without one)",
                                 param_hint="PROFILE")
    from robot.profile import load_profile

    given = [n for n, v in (("--walk", walk), ("--clip", clip), ("--puppet", puppet), ("--replay", replay)) if v]
    if len(given) != 1:
        raise typer.BadParameter("give exactly one source of --walk, --clip, --puppet, --replay "
                                 f"(got {', '.join(given) or 'none'})")
    if not walk and any(v is not None for v in (speed, step_length, cadence, turn_radius)):
        raise typer.BadParameter("--speed, --step-length, --cadence and --turn-radius go with --walk")
    if physics and not sim:
        raise typer.BadParameter("--physics runs MuJoCo under the simulated servos: add --sim", param_hint="--physics")
    if lockstep and not sim:
        raise typer.BadParameter("--lockstep runs the simulated servos on simulated time: add --sim",
                                 param_hint="--lockstep")
    if record is not None:
        output(record, (".mcap",), "--record")
    for path, option in ((clip, "--clip"), (replay, "--replay")):
        if path is not None:
            readable(path, option)
    robot = load_profile(profile)
    if robot.kind == "puppet":
        raise typer.BadParameter(f"{profile} is a puppet profile (moved by hand, torque off): drive a robot",
                                 param_hint="PROFILE")
    pup = _puppet_profile(puppet) if puppet is not None else None
    hz = float(rate or robot.rate_hz)
    say = lambda m: print(m, file=sys.stderr)   # noqa: E731
    kw = dict(duration=duration, rate_hz=hz, sim=sim, say=say, record=record, physics=physics, lockstep=lockstep,
              status=_status if sys.stderr.isatty() else None)
    from retarget.drive import check_lockstep, clip_angles, replay_angles, run_job

    if lockstep:     # before a walk is planned or a file read: the refusal is the only line
        check_lockstep(robot, pup)

    def drive_profile(robot, **kw):
        return run_job(robot, **kw).summary()

    if walk:
        from retarget.gait import Path as GaitPath
        from retarget.gait.robot import RobotGait

        path = GaitPath.arc(turn_radius, 0.0) if turn_radius is not None else None
        if sys.stderr.isatty():      # a swing shaped for the servos can take tens of seconds to plan
            print("planning the walk (every servo's speed and torque checked before anything is sent) ...",
                  end="", file=sys.stderr, flush=True)
        began = time.perf_counter()
        try:
            rw = RobotGait(robot).walk(speed=speed, step_length=step_length, cadence=cadence,
                                       duration=duration if duration is not None else 10.0, rate=hz, path=path)
        finally:
            if sys.stderr.isatty():
                print("\r\033[K", end="", file=sys.stderr, flush=True)
        if sys.stderr.isatty():
            say(f"planned the walk in {time.perf_counter() - began:.1f} s")
        for note in rw.notes:
            say(f"note: {note}")
        # with the settings it was planned with ([walk.fast] where the profile's own were slowed), for its stabiliser
        summary = drive_profile(rw.profile, angles=rw.angles, walk=True, **kw)
    elif replay is not None:
        summary = drive_profile(robot, angles=replay_angles(replay, robot, hz), **kw)
    elif clip is not None:
        from rig.formats import read_clip

        summary = drive_profile(robot, angles=clip_angles(read_clip(clip), robot, hz), **kw)
    else:
        summary = drive_profile(robot, puppet=pup, **kw)
    summary["recording"] = str(record) if record is not None else None
    if sys.stderr.isatty():
        print(file=sys.stderr)
    if record is not None and not as_json:
        say(f"recorded {record}: open it in Foxglove (foxglove.dev, or the desktop app): 3D panel for the body "
            f"(/robot/tf), Plot for /robot/goals and /robot/joints, Log for /supervisor/events; "
            f"`marionette export {record} --out run.bvh` writes it as BVH")
    if as_json:
        print(json.dumps(summary))
    else:
        print("\n".join(f"{k}: {v}" for k, v in summary.items()))


def _puppet_profile(path: Path):
    """The --puppet profile, refused (exit 2) unless it is a puppet's."""
    from robot.profile import load_profile

    pup = load_profile(path)
    if pup.kind != "puppet":
        raise typer.BadParameter(f"{path} is a {pup.kind} profile, not a puppet", param_hint="--puppet")
    return pup


def _networked(profile, puppet, publish, subscribe, *, given_others, sim, duration, rate, as_json, zs, allow, wait,
               name) -> None:
    """The Zenoh branches: a capture machine (--puppet --publish, no robot) or a robot machine (--subscribe)."""
    from robot.profile import load_profile

    if given_others:
        raise typer.BadParameter(f"{', '.join(given_others)} do not go with --publish/--subscribe")
    if subscribe is None:
        if profile is not None or puppet is None:
            raise typer.BadParameter("--publish without --subscribe publishes a puppet: give --puppet PUPPET_PROFILE "
                                     "and no robot PROFILE", param_hint="--publish")
        pup = _puppet_profile(readable(puppet, "--puppet"))
        return net.publish_puppet(pup, publish, zs, duration=duration, rate=rate, sim=sim, name=name,
                                  as_json=as_json)
    if profile is None or puppet is not None:
        raise typer.BadParameter("--subscribe drives a robot: give its PROFILE and no other source",
                                 param_hint="--subscribe")
    robot = load_profile(readable(profile, "PROFILE"))
    if robot.kind == "puppet":
        raise typer.BadParameter(f"{profile} is a puppet profile (moved by hand, torque off): drive a robot",
                                 param_hint="PROFILE")
    net.drive_remote(robot, subscribe, zs, duration=duration, rate=rate, sim=sim, allow=allow, wait=wait,
                     publish=publish, as_json=as_json)
