"""Legs re-solved onto grounded foot targets: stance feet pinned flat to the floor (y = 0), no foot point below it.

The floor is the target's rest floor, y = 0 in the H-Anim frame (the soles' sites rest there). The feet of a
retargeted clip float, sink and slide wherever the two bodies' proportions differ; here each foot gets a target
(position and orientation of its ankle) from :mod:`retarget.feet`, the root comes down where a leg could not reach
its target, and each leg is solved in closed form on the robot's own servo axes (:class:`retarget.ik.ServoLimb`),
so the result is a pose the robot can hold, within its limits wherever the target allows one.
"""
from __future__ import annotations

import numpy as np

from rig.clip import Clip
from rig.fk import world_rotations_translations
from rig.rotation import matrix_to_quat, quat_slerp, quat_to_matrix, axis_matrix
from robot.profile import Profile

from . import feet
from .ik import ServoLimb

LEGS = {"l_leg": ("l_hip", "l_knee", "l_talocrural"), "r_leg": ("r_hip", "r_knee", "r_talocrural")}


def foot_points(skel, ankle: int) -> np.ndarray:
    """(P, 3) rest offsets from the ankle of every point of its foot: the joints below it and their sites."""
    below = [ankle]
    for k in range(ankle + 1, len(skel)):
        if skel.parents[k] in below:
            below.append(k)
    pts = [skel.centers[k] - skel.centers[ankle] for k in below]
    pts += [skel.centers[s.joint] + s.offset - skel.centers[ankle] for s in skel.sites if s.joint in below]
    return np.array(pts)


def _heading(r: np.ndarray, forward: np.ndarray) -> np.ndarray:
    """(F,) yaw (rad, about +y) of a foot whose rest forward vector is ``forward``, turned by r (F, 3, 3)."""
    f = r @ forward
    return np.arctan2(f[:, 0], f[:, 2]) - np.arctan2(forward[0], forward[2])


def _lowest(pos: np.ndarray, rot: np.ndarray, pts: np.ndarray) -> np.ndarray:
    return pos[:, 1] + np.einsum("fb,pb->fp", rot[:, 1], pts).min(axis=1)


def ground(clip: Clip, profile: Profile, reach: dict[str, float]) -> tuple[Clip, dict]:
    """The clip with both legs re-solved on grounded foot targets, and what was done. ``reach`` is each leg's
    longest hip-to-ankle distance (m)."""
    skel = clip.skeleton
    f = clip.frames
    out = Clip(skel, clip.rotations.copy(), clip.root_position.copy(), clip.rate, None, dict(clip.meta))
    wr, wt = world_rotations_translations(skel, out.rotations, out.root_position)
    pts = {key: foot_points(skel, skel.index(names[2])) for key, names in LEGS.items()}
    low = np.stack([_lowest(wt[:, skel.index(n[2])], wr[:, skel.index(n[2])], pts[k]) for k, n in LEGS.items()])
    # files disagree on where the root's rest offset puts the floor (Hips at the origin, at hip height, in cm);
    # the lower foot is on the ground in most frames of any clip that stands or walks, so its median height is
    # the clip's floor
    floor = float(np.median(low.min(axis=0)))
    out.root_position[:, 1] -= floor
    wt[..., 1] -= floor
    targets, report = {}, {"floor_offset_m": round(-floor, 4)}
    for key, (hip, knee, ankle) in LEGS.items():
        a = skel.index(ankle)
        foot = pts[key]
        rest_height = -foot[:, 1].min()  # ankle above the floor when the foot is flat
        forward = foot[np.argmax(foot[:, 2])] * [1, 0, 1]
        low = _lowest(wt[:, a], wr[:, a], foot)
        mask, thr = feet.stance(low, wt[:, a], clip.rate, reach[key])
        w, lead, which = feet.pin_weights(mask)
        pos, rot = wt[:, a].copy(), wr[:, a].copy()
        r = feet.runs(mask)
        if len(r):
            yaw = _heading(wr[:, a], forward)
            seg = np.zeros(f, int)
            seg[mask] = np.repeat(np.arange(len(r)), r[:, 1] - r[:, 0])
            n = np.bincount(seg[mask], minlength=len(r))
            pin = np.stack([np.bincount(seg[mask], wt[mask, a, k], len(r)) / n for k in range(3)], axis=1)
            pin[:, 1] = rest_height
            # circular mean, so a heading near +-pi does not average to zero
            head = np.arctan2(np.bincount(seg[mask], np.sin(yaw[mask]), len(r)),
                              np.bincount(seg[mask], np.cos(yaw[mask]), len(r)))
            flat = matrix_to_quat(axis_matrix(1, head))
            k = which >= 0
            pos[k] += np.stack([lead[k], w[k], lead[k]], axis=1) * (pin[which[k]] - pos[k])
            q = quat_slerp(matrix_to_quat(rot[k]), flat[which[k]], lead[k])
            rot[k] = quat_to_matrix(q)
        lifted = np.maximum(-_lowest(pos, rot, foot), 0.0)  # nothing below the floor, swing feet included
        pos[:, 1] += lifted
        targets[key] = (pos, rot)
        report[key] = {"stance_frames": int(mask.sum()), "stance_runs": int(len(r)), "thresholds": thr,
                       "frames_lifted": int((lifted > 1e-9).sum()), "max_lift_m": round(float(lifted.max()), 4)}
    # a leg that cannot reach its target brings the root down: the smallest drop that puts the hip within reach
    drop = np.zeros(f)
    for key, (hip, _, _) in LEGS.items():
        d = wt[:, skel.index(hip)] - targets[key][0]
        horiz = d[:, 0] ** 2 + d[:, 2] ** 2
        length = reach[key]
        need = d[:, 1] - np.sqrt(np.maximum(length ** 2 - horiz, 0.0))
        drop = np.maximum(drop, np.where(np.linalg.norm(d, axis=1) > length, need, 0.0))
    out.root_position[:, 1] -= drop
    wr, wt = world_rotations_translations(skel, out.rotations, out.root_position)
    for key, (hip, knee, ankle) in LEGS.items():
        limb = ServoLimb(profile, hip, knee, ankle)
        p = skel.parents[skel.index(hip)]
        base = np.zeros((f, 4, 4))
        base[:, :3, :3], base[:, :3, 3], base[:, 3, 3] = wr[:, p], wt[:, p], 1.0
        pos, rot = targets[key]
        q, info = limb.solve(pos, rot, base=base)
        heel = _heel_off(limb, pos, rot, base, pts[key], info)
        if heel is not None:
            rows, q[rows], info.limits_ok[rows], info.error[rows], angle = heel
            report[key]["heel_off_frames"] = int(len(rows))
            report[key]["heel_off_max_deg"] = round(float(np.degrees(angle.max(initial=0.0))), 1)
        out.rotations[:, limb.joints] = q
        report[key].update({"joints_resolved": [hip, knee, ankle], "frames_resolved": f,
                            "frames_out_of_reach": int((~info.reached).sum()),
                            "frames_outside_limits": int((~info.limits_ok).sum()),
                            "max_foot_error_m": round(float(np.max(info.error, initial=0.0)), 6)})
    report["root_lowered_frames"] = int((drop > 1e-9).sum())
    report["root_lowered_max_m"] = round(float(drop.max(initial=0.0)), 4)
    return out, report


#: plantar flexions (rad) tried, smallest first, for a foot the leg cannot hold flat within its limits; the first
#: that works is then narrowed by bisection, so the heel rises smoothly rather than in 5-degree steps
HEEL_OFF = np.radians(np.arange(5.0, 50.0, 5.0))
BISECT = 5


def _heel_off(limb, pos, rot, base, pts, info):
    """Where a leg cannot hold its foot flat within its limits (late stance: the hip would pass its extension
    stop), lift the heel: turn the foot about its foremost sole point, which stays where it was (so the contact
    does not slide), by the smallest angle the leg can reach within its limits. (rows, q, limits_ok, error, angle)
    of the rows a heel lift helped, or None."""
    rows = np.flatnonzero(~info.limits_ok)
    if not len(rows):
        return None
    sole = pts[pts[:, 1] <= pts[:, 1].min() + 1e-9]
    pivot = sole[np.argmax(sole[:, 2])]
    contact = pos[rows] + rot[rows] @ pivot

    def tilted(beta, k):  # the leg solved with the foot of rows k turned by beta (rad, per row) about the pivot
        r = rot[rows[k]] @ axis_matrix(0, beta)
        return limb.solve(contact[k] - r @ pivot, r, base=base[rows[k]])

    q, found = np.zeros((len(rows), 3, 4)), np.zeros(len(rows))
    ok, err = np.zeros(len(rows), bool), np.zeros(len(rows))
    left = np.ones(len(rows), bool)
    for beta in HEEL_OFF:
        k = np.flatnonzero(left)
        qk, inf = tilted(np.full(len(k), beta), k)
        take = k[inf.limits_ok]
        q[take], ok[take], err[take], found[take] = qk[inf.limits_ok], True, inf.error[inf.limits_ok], beta
        left[take] = False
        if not left.any():
            break
    k = np.flatnonzero(ok)
    lo, hi = np.maximum(found[k] - HEEL_OFF[0], 0.0), found[k]
    for _ in range(BISECT):
        mid = 0.5 * (lo + hi)
        qk, inf = tilted(mid, k)
        good = inf.limits_ok
        q[k[good]], err[k[good]] = qk[good], inf.error[good]
        hi, lo = np.where(good, mid, hi), np.where(good, lo, mid)
    found[k] = hi
    return rows[k], q[k], ok[k], err[k], found[k]
