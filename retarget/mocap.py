"""Motion capture onto a robot: a BVH clip from Blender, CMU, Mixamo, Biovision, Bandai-Namco or MakeHuman
retargeted onto a robot profile, with a report of everything that was changed on the way.

Steps (each batch-first over frames):
1. Up axis: a Z-up file is turned into the H-Anim frame (``up="auto"`` reads it from the rest skeleton's extent).
2. Names: the built-in convention that explains most joints (or the user's map).
3. A first frame far from the second (a calibration T-pose) is dropped.
4. Joint space: rest poses mapped per joint by bone direction (:class:`retarget.retarget.Retargeter` with the
   profile, which also maps a straight human knee onto the robot's straightest knee).
5. Feet: stance detected from the clip, stance feet pinned flat to the floor, nothing below it; both legs
   re-solved on the servo axes (:mod:`retarget.grounding`).
6. Limits: arms re-solved on the servo axes (same hand position) in the frames where a servo would clamp; the
   answer is within the limits, and where no pose within them reaches the hand the report says by how much
   the hand misses.
7. The pose is read back through the robot's actuators, so what comes out is what the servos can express; the
   limits still exceeded are reported with their size (the drive's limit check clamps them).
"""
from __future__ import annotations

import numpy as np

from rig import namemaps
from rig.clip import Clip
from rig.fk import world_rotations_translations
from rig.rotation import quat_mul, quat_conj
from rig.upaxis import to_y_up
from robot.actuation import actuator_to_joint_rotations, joint_to_actuator_angles
from robot.profile import Profile

from .errors import RetargetError
from .grounding import LEGS, ground
from .ik import ServoLimb
from .retarget import Retargeter
from .restmap import hinge_limits, reference_bend

ARMS = {"l_arm": ("l_shoulder", "l_elbow", "l_radiocarpal"), "r_arm": ("r_shoulder", "r_elbow", "r_radiocarpal")}
#: a first frame that turns some joint this far (rad) from the second, where the clip otherwise moves little from
#: frame to frame, is a calibration pose, not motion
CALIBRATION_JUMP = np.radians(30.0)
#: rad past a limit that counts as a clamp (rounding of the Euler read-back stays far below it)
CLAMP_TOL = 1e-6


def _step_angles(clip: Clip, joints: list[int]) -> np.ndarray:
    """(F-1,) largest turn (rad) of any of ``joints`` from one frame to the next."""
    q = clip.rotations[:, joints]
    d = np.abs(np.sum(q[1:] * q[:-1], axis=-1)).clip(0.0, 1.0)
    return (2 * np.arccos(d)).max(axis=1)


def drop_calibration_frame(clip: Clip, joints: list[int]) -> tuple[Clip, dict | None]:
    """The clip without a first frame that is a calibration pose, and what was dropped (None if nothing)."""
    if clip.frames < 3 or not joints:
        return clip, None
    steps = _step_angles(clip, joints)
    typical = float(np.median(steps[1:]))
    if steps[0] < CALIBRATION_JUMP or steps[0] < 10 * typical:
        return clip, None
    off = None if clip.offsets is None else clip.offsets[1:]
    kept = Clip(clip.skeleton, clip.rotations[1:], clip.root_position[1:], clip.rate, off, dict(clip.meta))
    return kept, {"frames": [0], "reason": "calibration pose", "jump_deg": round(float(np.degrees(steps[0])), 1),
                  "typical_step_deg": round(float(np.degrees(typical)), 2)}


def clamps(profile: Profile, angles: np.ndarray) -> dict:
    """How far past its limits (rad) each actuator is asked: fraction of frames with any clamp, and per actuator
    the frames and the largest excess in degrees."""
    lo, hi = profile.limits
    excess = np.maximum(np.maximum(lo - angles, angles - hi), 0.0)
    hit = excess > CLAMP_TOL
    per = {a.name: {"frames": int(hit[:, k].sum()), "max_deg": round(float(np.degrees(excess[:, k].max())), 3)}
           for k, a in enumerate(profile.actuators) if hit[:, k].any()}
    return {"fraction_of_frames": round(float(hit.any(axis=1).mean()), 4) if len(angles) else 0.0,
            "max_deg": round(float(np.degrees(excess.max(initial=0.0))), 3), "actuators": per}


def servo_pose(clip: Clip, profile: Profile) -> tuple[Clip, np.ndarray]:
    """The clip as the robot's actuators express it (the root's turn kept), and the actuator angles (F, A)."""
    angles = joint_to_actuator_angles(profile, clip.rotations)
    q = actuator_to_joint_rotations(profile, angles)
    q[:, 0] = clip.rotations[:, 0]
    return Clip(clip.skeleton, q, clip.root_position, clip.rate, None, dict(clip.meta)), angles


def _leg_reach(profile: Profile) -> dict[str, float]:
    """Longest hip-to-ankle distance (m) per leg: at the knee's straightest allowed bend."""
    skel, c = profile.skeleton, profile.skeleton.centers
    limits = hinge_limits(profile)
    out = {}
    for key, names in LEGS.items():
        h, k, a = (skel.index(n) for n in names)
        bend = reference_bend(skel, *limits.get(k, (skel.lower[k, 0], skel.upper[k, 0])), (h, k, a))
        out[key] = float(np.linalg.norm(c[k] - c[h] + bend @ (c[a] - c[k])))
    return out


def _resolve_arms(clip: Clip, profile: Profile) -> dict:
    """Arms re-solved (same hand position, on the servo axes) in the frames where an arm servo would clamp."""
    skel = clip.skeleton
    lo, hi = profile.limits
    out = {}
    for key, names in ARMS.items():
        if not all(n in skel for n in names):
            continue
        try:
            limb = ServoLimb(profile, *names)
        except RetargetError:
            continue  # an arm the profile does not drive as a servo limb is left as mapped
        angles = joint_to_actuator_angles(profile, clip.rotations)
        cols = [k for k, a in enumerate(profile.actuators) if a.joint in {skel.names[j] for j in limb.joints}]
        bad = np.any((angles[:, cols] < lo[cols] - CLAMP_TOL) | (angles[:, cols] > hi[cols] + CLAMP_TOL), axis=1)
        if not bad.any():
            out[key] = {"frames_resolved": 0}
            continue
        wr, wt = world_rotations_translations(skel, clip.rotations[bad], clip.root_position[bad])
        p = skel.parents[limb.joints[0]]
        base = np.zeros((int(bad.sum()), 4, 4))
        base[:, :3, :3], base[:, :3, 3], base[:, 3, 3] = wr[:, p], wt[:, p], 1.0
        q, info = limb.solve(wt[:, limb.joints[2]], base=base)
        rot = clip.rotations[bad]
        # keep the hand's world turn: the wrist takes what the new forearm turn leaves of it
        old = rot[:, limb.joints[0]], rot[:, limb.joints[1]]
        rot[:, list(limb.joints[:2])] = q[:, :2]
        rot[:, limb.joints[2]] = quat_mul(quat_conj(quat_mul(q[:, 0], q[:, 1])),
                                          quat_mul(quat_mul(old[0], old[1]), rot[:, limb.joints[2]]))
        clip.rotations[bad] = rot
        # the solver's answer is inside every limit either way; where no swivel reaches the hand within them it
        # is the closest it found, and the hand misses by ``error``
        out[key] = {"joints_resolved": list(names), "frames_resolved": int(bad.sum()),
                    "frames_hand_on_target": int((info.error < 1e-6).sum()),
                    "max_hand_error_m": round(float(info.error.max()), 6)}
    return out


def retarget_mocap(clip: Clip, profile: Profile, *, up: str = "auto", names: dict[str, str] | None = None):
    """(clip on the profile's skeleton, actuator angles (F, A) rad, report dict)."""
    report: dict = {"source": {"joints": len(clip.skeleton), "frames": clip.frames, "rate_hz": clip.rate}}
    clip, axis = to_y_up(clip, up)
    report["up_axis"] = axis
    if names is None:
        convention, names = namemaps.detect(clip.skeleton.names)
    else:
        convention, names = "user", namemaps.apply(clip.skeleton.names, names)
    report["names"] = {"convention": convention, "mapped": len(names), "joints": len(clip.skeleton),
                       "coverage": round(len(names) / len(clip.skeleton), 3)}
    rt = Retargeter(clip.skeleton, profile.skeleton, names=names, profile=profile)
    report["names"]["matched_on_robot"] = len(rt.pairs)
    clip, dropped = drop_calibration_frame(clip, sorted({s for s, _ in rt.pairs}))
    report["frames_dropped"] = dropped or {"frames": []}
    mapped = rt(clip)
    _, before = servo_pose(mapped, profile)
    report["clamps_before"] = clamps(profile, before)
    grounded, report["feet"] = ground(mapped, profile, _leg_reach(profile))
    report["arms"] = _resolve_arms(grounded, profile)
    out, angles = servo_pose(grounded, profile)
    report["clamps_left"] = clamps(profile, angles)
    report["frames"] = out.frames
    return out, angles, report
