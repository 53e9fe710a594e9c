"""`marionette retarget IN.bvh --profile P --out OUT.bvh`: a motion-capture clip onto a robot, with a report."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import typer

from retarget import RetargetError


def register(app: typer.Typer) -> None:
    app.command("retarget")(retarget_cmd)


def retarget_cmd(
        clip_path: Path = typer.Argument(..., metavar="IN.bvh", help="Motion capture (BVH) in any up axis and units"),
        profile: Path = typer.Option(..., "--profile", help="Robot profile (TOML) to retarget onto"),
        out: Path = typer.Option(..., "--out", help="Retargeted clip on the robot's skeleton (BVH, metres)"),
        up: str = typer.Option("auto", "--up", help="Up axis of the file: auto (from the rest skeleton), y or z"),
        name_map: Optional[Path] = typer.Option(None, "--map", help="Name map (TOML/JSON: file joint = H-Anim joint)"),
        as_json: bool = typer.Option(False, "--json", help="Print the report as JSON")):
    """Retarget a BVH clip onto a robot: rest poses mapped by bone direction, a calibration first frame dropped,
    stance feet pinned to the floor, legs and clamping arms re-solved on the robot's servos; prints what changed."""
    from rig.bvh import read_bvh, write_bvh
    from rig.namemaps import load_map
    from robot.profile import load_profile
    from retarget.mocap import retarget_mocap

    if up not in ("auto", "y", "z"):
        raise RetargetError(f"--up must be auto, y or z, got {up!r}")
    if out.suffix.lower() != ".bvh":
        raise RetargetError(f"--out must be a .bvh file, got {str(out)!r}")
    if not out.parent.exists():
        raise RetargetError(f"--out: no such directory {str(out.parent)!r}")
    names = None if name_map is None else load_map(name_map)
    result, _, report = retarget_mocap(read_bvh(clip_path), load_profile(profile), up=up, names=names)
    write_bvh(result, out)
    report["out"] = str(out)
    if as_json:
        print(json.dumps(report))
        return
    n, c = report["names"], report["clamps_left"]
    print(f"{clip_path}: {report['source']['frames']} frames, {n['convention']} names ({n['mapped']} of "
          f"{n['joints']} joints, {n['matched_on_robot']} on the robot), {report['up_axis']}-up")
    if report["frames_dropped"]["frames"]:
        d = report["frames_dropped"]
        print(f"  dropped frame 0: {d['reason']} {d['jump_deg']} deg from frame 1")
    for key in ("l_leg", "r_leg"):
        f = report["feet"][key]
        print(f"  {key}: {f['stance_frames']} stance frames in {f['stance_runs']} runs pinned, "
              f"{f.get('heel_off_frames', 0)} with the heel lifted, {f['frames_outside_limits']} outside limits")
    for key, a in report["arms"].items():
        if a["frames_resolved"]:
            print(f"  {key}: {a['frames_resolved']} frames re-solved within limits, the hand on target in "
                  f"{a['frames_hand_on_target']} (misses by up to {a['max_hand_error_m']} m)")
    b = report["clamps_before"]
    print(f"  clamped frames: {b['fraction_of_frames']:.1%} before, {c['fraction_of_frames']:.1%} left "
          f"(largest {c['max_deg']} deg)")
    for name, v in c["actuators"].items():
        print(f"    {name}: {v['frames']} frames, up to {v['max_deg']} deg past its limit")
    print(f"  wrote {out}")
