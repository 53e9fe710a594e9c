"""Small motion-capture clips in the naming, unit, rest-pose and up-axis conventions of real files, generated from
one walk so every convention carries the same motion.

The walk is built in metres in the H-Anim frame: each foot is planted for 60 % of a 1.1 s cycle and swings in an
arc for the rest, the hips ride as high as the legs allow (so the knees are near straight in mid stance), and the
legs are solved in the sagittal plane. Arms hang from a T-pose rest and swing against the legs. Each convention
is a list of (joint, role, parent, offset in m); roles say which motion a joint carries (none: it stays at rest,
as zero-length and twist bones do).
"""
from __future__ import annotations

import numpy as np

from rig import Clip, Skeleton, Site
from rig.rotation import axis_matrix, matrix_to_quat, quat_to_matrix
from rig.upaxis import Z_UP_TO_Y_UP

THIGH = SHANK = 0.45
ANKLE_H = 0.08
HIP = np.array([0.09, -0.07, 0.0])
CYCLE, STANCE, STRIDE = 1.1, 0.6, 0.8


def _legs(side, parent, names, toe=True):
    """(name, role, parent, offset) rows of one leg under ``parent``; names: hip, knee, ankle, toe."""
    x = 1 if side == "l" else -1
    rows = [(names[0], f"{side}_hip", parent, HIP * [x, 1, 1]), (names[1], f"{side}_knee", names[0], (0, -THIGH, 0)),
            (names[2], f"{side}_ankle", names[1], (0, -SHANK, 0))]
    if toe:
        rows.append((names[3], None, names[2], (0, -0.05, 0.12)))
    return rows


def _arm(side, parent, names, collar=True):
    x = 1 if side == "l" else -1
    rows = []
    if collar:
        rows.append((names[0], None, parent, (0.03 * x, 0.17, 0)))
        parent = names[0]
    sh = (0.14 * x, 0, 0) if collar else (0.17 * x, 0.17, 0)
    rows += [(names[1], f"{side}_shoulder", parent, sh), (names[2], f"{side}_elbow", names[1], (0.28 * x, 0, 0)),
             (names[3], None, names[2], (0.26 * x, 0, 0))]
    return rows


def _sides(fmt_l, fmt_r):
    return {"l": fmt_l, "r": fmt_r}


def convention(name: str):
    """Rows (name, role, parent, offset m), the file's unit in metres, and a name prefix."""
    if name == "mixamo":  # Hips children: legs down, spine up, their mean points down; cm; T-pose
        rows = [("Hips", "root", None, (0, 0, 0)), ("Spine", "spine", "Hips", (0, 0.1, 0)),
                ("Spine1", None, "Spine", (0, 0.12, 0)), ("Spine2", "chest", "Spine1", (0, 0.13, 0)),
                ("Neck", None, "Spine2", (0, 0.2, 0)), ("Head", None, "Neck", (0, 0.1, 0.02))]
        for s, side in (("l", "Left"), ("r", "Right")):
            rows += _legs(s, "Hips", [f"{side}UpLeg", f"{side}Leg", f"{side}Foot", f"{side}ToeBase"])
            rows += _arm(s, "Spine2", [f"{side}Shoulder", f"{side}Arm", f"{side}ForeArm", f"{side}Hand"])
        return rows, 0.01, "mixamorig:"
    if name == "cmu":  # zero-length LHipJoint/RHipJoint; units of about 5.6 cm
        rows = [("Hips", "root", None, (0, 0, 0)), ("LowerBack", "spine", "Hips", (0, 0.1, 0)),
                ("Spine", None, "LowerBack", (0, 0.12, 0)), ("Spine1", "chest", "Spine", (0, 0.13, 0)),
                ("Neck", None, "Spine1", (0, 0.2, 0)), ("Neck1", None, "Neck", (0, 0.05, 0)),
                ("Head", None, "Neck1", (0, 0.05, 0.02))]
        for s, side, j in (("l", "Left", "LHipJoint"), ("r", "Right", "RHipJoint")):
            rows.append((j, None, "Hips", (0, 0, 0)))
            rows += _legs(s, j, [f"{side}UpLeg", f"{side}Leg", f"{side}Foot", f"{side}ToeBase"])
            rows += _arm(s, "Spine1", [f"{side}Shoulder", f"{side}Arm", f"{side}ForeArm", f"{side}Hand"])
        return rows, 0.056, ""
    if name == "biovision":  # collars, LeftShoulder is the shoulder; inches
        rows = [("Hips", "root", None, (0, 0, 0)), ("Chest", "chest", "Hips", (0, 0.35, 0)),
                ("Neck", None, "Chest", (0, 0.2, 0)), ("Head", None, "Neck", (0, 0.1, 0.02))]
        for s, side in (("l", "Left"), ("r", "Right")):
            rows += _legs(s, "Hips", [f"{side}Hip", f"{side}Knee", f"{side}Ankle"], toe=False)
            rows += _arm(s, "Chest", [f"{side}Collar", f"{side}Shoulder", f"{side}Elbow", f"{side}Wrist"])
        return rows, 0.0254, ""
    if name == "bandai":  # Bandai-Namco names; cm
        rows = [("Hips", "root", None, (0, 0, 0)), ("Spine", "spine", "Hips", (0, 0.12, 0)),
                ("Chest", "chest", "Spine", (0, 0.23, 0)), ("Neck", None, "Chest", (0, 0.2, 0)),
                ("Head", None, "Neck", (0, 0.1, 0.02))]
        for s, side in (("l", "L"), ("r", "R")):
            rows += _legs(s, "Hips", [f"UpperLeg_{side}", f"LowerLeg_{side}", f"Foot_{side}", f"Toes_{side}"])
            rows += _arm(s, "Chest", [f"Shoulder_{side}", f"UpperArm_{side}", f"LowerArm_{side}", f"Hand_{side}"])
        return rows, 0.01, ""
    if name == "makehuman":  # MakeHuman's default rig as Blender writes it: Z-up, twist bones, metres
        rows = [("root", "root", None, (0, 0, 0)), ("spine05", "spine", "root", (0, 0.1, 0)),
                ("spine04", None, "spine05", (0, 0.06, 0)), ("spine03", None, "spine04", (0, 0.06, 0)),
                ("spine02", None, "spine03", (0, 0.06, 0)), ("spine01", "chest", "spine02", (0, 0.07, 0)),
                ("neck01", None, "spine01", (0, 0.2, 0)), ("head", None, "neck01", (0, 0.1, 0.02))]
        for s, side in (("l", "L"), ("r", "R")):
            x = 1 if s == "l" else -1
            rows.append((f"pelvis.{side}", None, "root", (0, 0, 0)))
            rows += _legs(s, f"pelvis.{side}", [f"upperleg01.{side}", f"lowerleg01.{side}", f"foot.{side}",
                                                f"toe1-1.{side}"])
            rows += [(f"clavicle.{side}", None, "spine01", (0.03 * x, 0.17, 0)),
                     (f"upperarm01.{side}", f"{s}_shoulder", f"clavicle.{side}", (0.14 * x, 0, 0)),
                     (f"upperarm02.{side}", None, f"upperarm01.{side}", (0.14 * x, 0, 0)),
                     (f"lowerarm01.{side}", f"{s}_elbow", f"upperarm02.{side}", (0.14 * x, 0, 0)),
                     (f"wrist.{side}", None, f"lowerarm01.{side}", (0.26 * x, 0, 0))]
        return rows, 1.0, ""
    raise ValueError(name)


def _walk(t):
    """Ankle positions (F, 2, 3) (left, right) and root height (F,), m, of the walk at times t (F,)."""
    v = STRIDE / CYCLE
    ankles = np.zeros((len(t), 2, 3))
    for k, phase in enumerate((0.0, 0.5)):
        u = (t / CYCLE + phase) % 1.0
        n = np.floor(t / CYCLE + phase)
        start = (n + 0.5) * STRIDE - phase * STRIDE  # each foot lands a stride ahead of where it left
        swing = np.clip((u - STANCE) / (1 - STANCE), 0, 1)
        s = 0.5 - 0.5 * np.cos(np.pi * swing)
        ankles[:, k, 2] = start + STRIDE * s - 0.5 * STRIDE + 0.05
        ankles[:, k, 1] = ANKLE_H + 0.06 * np.sin(np.pi * swing)
        ankles[:, k, 0] = HIP[0] * (1 if k == 0 else -1)
    z = v * t
    reach = 0.995 * (THIGH + SHANK)
    horiz = np.abs(ankles[:, :, 2] - z[:, None])
    hip_y = (ankles[:, :, 1] + np.sqrt(reach ** 2 - horiz ** 2)).min(axis=1)
    return ankles, np.minimum(hip_y, ANKLE_H + 2 * THIGH * np.cos(np.radians(7.5))) - HIP[1], z


def _leg_angles(hip, ankle):
    """Hip flexion and knee flexion (rad) of a sagittal two-link leg from hip (F, 3) to ankle (F, 3)."""
    d = ankle - hip
    dist = np.hypot(d[:, 1], d[:, 2])
    k = np.arccos(np.clip((THIGH ** 2 + SHANK ** 2 - dist ** 2) / (2 * THIGH * SHANK), -1, 1))
    knee = np.pi - k
    alpha = np.arctan2(d[:, 2], -d[:, 1])
    return alpha + np.arcsin(np.clip(SHANK * np.sin(knee) / dist, -1, 1)), knee


def walk_clip(name: str, frames: int = 90, rate: float = 30.0, calibration: bool = False, still: bool = False):
    """A clip of the walk (or, ``still``, straight-legged standing) on a convention's skeleton, in its units and
    up axis; ``calibration`` puts a T-pose (all joints at rest) in front as frame 0."""
    rows, unit, prefix = convention(name)
    names = [prefix + r[0] for r in rows]
    index = {r[0]: i for i, r in enumerate(rows)}
    parents = [-1 if r[2] is None else index[r[2]] for r in rows]
    centers = np.zeros((len(rows), 3))
    for i, r in enumerate(rows):
        centers[i] = (centers[parents[i]] if parents[i] >= 0 else 0) + np.asarray(r[3], float)
    role = {r[1]: i for i, r in enumerate(rows) if r[1]}
    t = np.arange(frames) / rate
    if still:
        root_y = np.full(frames, ANKLE_H + THIGH + SHANK - HIP[1])
        ankles = np.zeros((frames, 2, 3))
        ankles[:, 0], ankles[:, 1] = [HIP[0], ANKLE_H, 0], [-HIP[0], ANKLE_H, 0]
        z = np.zeros(frames)
    else:
        ankles, root_y, z = _walk(t)
    rot = np.broadcast_to(np.eye(3), (frames, len(rows), 3, 3)).copy()
    root = np.stack([np.zeros(frames), root_y, z], axis=1)
    for k, s in enumerate("lr"):
        hip = root + HIP * [1 if s == "l" else -1, 1, 1]
        hf, kf = _leg_angles(hip, ankles[:, k])
        rot[:, role[f"{s}_hip"]] = axis_matrix(0, -hf)
        rot[:, role[f"{s}_knee"]] = axis_matrix(0, kf)
        rot[:, role[f"{s}_ankle"]] = axis_matrix(0, hf - kf)  # foot kept flat
        x = 1 if s == "l" else -1
        hang = x * (np.pi / 2 - 0.15)
        swing = 0.0 if still else (0.3 if s == "l" else -0.3) * np.sin(2 * np.pi * t / CYCLE)
        down = axis_matrix(2, np.full(frames, -hang))
        rot[:, role[f"{s}_shoulder"]] = axis_matrix(0, swing) @ down
        flex = axis_matrix(0, np.full(frames, -0.3))
        rot[:, role[f"{s}_elbow"]] = np.swapaxes(down, -1, -2) @ flex @ down
    if "chest" in role and not still:
        rot[:, role["chest"]] = axis_matrix(1, 0.05 * np.sin(2 * np.pi * t / CYCLE))
    q = matrix_to_quat(rot)
    if calibration:
        q = np.concatenate([np.tile([1.0, 0, 0, 0], (1, len(rows), 1)), q])
        root = np.concatenate([root[:1], root])
    sites = [Site(names[i] + "_end", i, np.array([0, 0, 0.05])) for i, r in enumerate(rows)
             if not any(p == i for p in parents)]
    skel = Skeleton(names, parents, centers / unit, sites=[Site(s.name, s.joint, s.offset / unit) for s in sites],
                    name=name)
    clip = Clip(skel, q, root / unit, rate)
    if name == "makehuman":  # Blender: Z-up, facing -Y
        r = Z_UP_TO_Y_UP.T
        skel = Skeleton(names, parents, skel.centers @ r.T, sites=[Site(s.name, s.joint, r @ s.offset)
                                                                   for s in skel.sites], name=name)
        clip = Clip(skel, matrix_to_quat(r @ quat_to_matrix(clip.rotations) @ r.T), clip.root_position @ r.T, rate)
    return clip

