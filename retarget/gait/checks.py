"""What a person checks on a generated walk: does a stance foot slide, does a swing foot scrape the ground, how
far do the joints move. Measured on the clip itself (forward kinematics), not on the targets."""
from __future__ import annotations

import numpy as np

from rig import Clip
from rig.rotation import wrap_angle

from .phases import FLAT, HEEL_OFF, HEEL_ROCKER, LEFT, SWING

SIDES = {LEFT: "l", 1: "r"}


def _runs(mask: np.ndarray):
    """(start, stop) index pairs of the True runs of a (F,) mask."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return np.flatnonzero(d == 1), np.flatnonzero(d == -1)


def foot_slip(clip: Clip, states: dict) -> float:
    """Largest horizontal drift (m) of a foot point that should hold still on the ground: the heel from strike
    until heel-off, the toe tip from foot-flat until lift-off. ``states`` maps leg -> (F,) phase state codes."""
    sites = clip.site_positions()
    names = [s.name for s in clip.skeleton.sites]
    worst = 0.0
    for leg, st in states.items():
        side = SIDES[leg]
        for site, held in ((f"{side}_heel", (st == HEEL_ROCKER) | (st == FLAT)),
                           (f"{side}_toe_tip", (st == FLAT) | (st == HEEL_OFF))):
            p = sites[:, names.index(site)][:, [0, 2]]
            for a, b in zip(*_runs(held)):
                worst = max(worst, float(np.max(np.linalg.norm(p[a:b] - p[a], axis=1))))
    return worst


def swing_clearance(clip: Clip, states: dict, ground: float) -> float:
    """Lowest height (m) above ``ground`` of any heel or toe site while its foot swings (negative: through the
    floor)."""
    sites = clip.site_positions()
    names = [s.name for s in clip.skeleton.sites]
    low = np.inf
    for leg, st in states.items():
        side = SIDES[leg]
        sw = st == SWING
        if sw.any():
            for site in (f"{side}_heel", f"{side}_toe_tip"):
                low = min(low, float(sites[sw, names.index(site), 1].min() - ground))
    return low


def joint_ranges(clip: Clip, joints=("l_hip", "l_knee", "l_talocrural", "humanoid_root"), order: str = "YZX",
                 frames=slice(None)) -> dict:
    """(min, max) of each joint's local angles, degrees, as {joint: {"x": (lo, hi), "y": ..., "z": ...}}.
    ``order`` YZX reads yaw, then roll, then the flexion angle about x, which suits the pelvis and the legs."""
    e = np.degrees(clip.euler(order)[frames])
    out = {}
    for j in joints:
        a = e[:, clip.skeleton.index(j)]
        out[j] = {ax: (float(a[:, order.index(ax.upper())].min()), float(a[:, order.index(ax.upper())].max()))
                  for ax in "xyz"}
    return out


def walk_summary(result, foot_width: float | None = None, min_zmp_margin: float | None = None) -> dict:
    """The gait summary the CLI prints: timing, the stance foot's worst slip and the worst ZMP margin (m).

    ``foot_width`` (m) of the soles for the support polygon; default 0.4 of the foot's length."""
    from .balance import zmp_margin

    sk = result.clip.skeleton
    states = {0: result.curves["l_state"], 1: result.curves["r_state"]}
    rest = sk.site_positions()
    ground = float(rest[:, 1].min())
    if min_zmp_margin is None:
        names = [s.name for s in sk.sites]
        length = float(rest[names.index("l_toe_tip"), 2] - rest[names.index("l_heel"), 2])
        width = 0.4 * length if foot_width is None else foot_width
        min_zmp_margin = zmp_margin(result.clip, width, ground)["min_margin"]
    tm = result.timing
    return {"cadence_spm": round(tm.cadence_spm, 3), "step_length_m": round(tm.step_length_m, 4),
            "speed_mps": round(tm.speed_mps, 4), "t_cycle_s": round(tm.t_cycle_s, 4), "t_ds_s": round(tm.t_ds_s, 4),
            "double_support_fraction": round(tm.double_support_fraction, 4),
            "stance_fraction": round(tm.stance_fraction, 4),
            "max_stance_foot_slip_m": float(foot_slip(result.clip, states)),
            "min_zmp_margin_m": round(float(min_zmp_margin), 5),
            "min_swing_clearance_m": round(swing_clearance(result.clip, states, ground), 5),
            "frames": result.clip.frames, "rate_hz": result.clip.rate}


def _sagittal(v, frame):
    """Angle (F,) rad of vectors ``v`` (F, 3) in the sagittal (y-z) plane of ``frame`` (F, 3, 3): 0 along its
    forward axis (+z), +pi/2 along its up axis (+y)."""
    local = np.einsum("fji,fj->fi", frame, v)  # frame^T v
    return np.arctan2(local[:, 1], local[:, 2])


def clinical_angles(clip: Clip, side: str = "l") -> dict:
    """Anatomical sagittal angles (F,) rad of one leg, the way gait laboratories report them, from the clip's
    joint positions and segment frames (so a rest pose that is not anatomically neutral does not shift them):

    hip     flexion (+) / extension (-): the thigh (hip -> knee) from the pelvis frame's downward vertical
    knee    flexion: the angle between the thigh and the shank (knee -> ankle), 0 = straight
    ankle   plantarflexion (+) / dorsiflexion (-): the foot (heel -> ball) from 90 deg to the shank
    Each is measured in the sagittal plane of the proximal segment (pelvis = sacroiliac, thigh, shank)."""
    sk = clip.skeleton
    w = clip.world()
    site = {s.name: s for s in sk.sites}[f"{side}_heel"]
    i = {n: sk.index(n) for n in ("sacroiliac", f"{side}_hip", f"{side}_knee", f"{side}_talocrural",
                                  f"{side}_metatarsophalangeal")}
    p = {n: w[:, j, :3, 3] for n, j in i.items()}
    r = {n: w[:, j, :3, :3] for n, j in i.items()}
    heel = p[f"{side}_talocrural"] + np.einsum("fij,j->fi", r[f"{side}_talocrural"], site.offset)
    thigh = p[f"{side}_knee"] - p[f"{side}_hip"]
    shank = p[f"{side}_talocrural"] - p[f"{side}_knee"]
    foot = p[f"{side}_metatarsophalangeal"] - heel
    r_thigh, r_shank = r[f"{side}_hip"], r[f"{side}_knee"]
    return {"hip": wrap_angle(_sagittal(thigh, r["sacroiliac"]) + 0.5 * np.pi),
            "knee": wrap_angle(_sagittal(thigh, r_thigh) - _sagittal(shank, r_thigh)),
            "ankle": wrap_angle(_sagittal(-shank, r_shank) - _sagittal(foot, r_shank) - 0.5 * np.pi)}


def gait_events(result, side: str = "l") -> dict:
    """The clinical sagittal numbers of one leg's steady strides (rad, one entry per whole stride (S,)), read from
    :func:`clinical_angles` at the gait events of the walk's step plan:

    hip_contact        hip flexion at heel strike
    hip_extension      peak hip extension (positive) from mid-stance to the strike
    hip_toe_off        hip flexion at toe-off (negative: extended)
    knee_stance        peak knee flexion of the loading response (strike to mid-stance)
    knee_swing         peak knee flexion in swing
    ankle_toe_off      ankle plantarflexion at toe-off
    Strides are swings that travel a whole stride (not the short first and last steps) and are followed by a
    stance and another swing of the same leg."""
    clip, plan = result.clip, result.plan
    leg = 0 if side == "l" else 1
    a = clinical_angles(clip, side)
    rate = clip.rate
    lift, strike, start, end = plan.of_leg(leg)
    fi = lambda tt: np.clip(np.round(np.asarray(tt) * rate).astype(int), 0, clip.frames - 1)  # noqa: E731
    out = {k: [] for k in ("hip_contact", "hip_extension", "hip_toe_off", "knee_stance", "knee_swing",
                           "ankle_toe_off")}
    full = end - start > 1.99 * plan.timing.step_length_m
    for i in np.flatnonzero(full[:-1] & full[1:]):
        l0, s0, l1 = fi(lift[i]), fi(strike[i]), fi(lift[i + 1])
        mid = (s0 + l1) // 2
        out["hip_contact"].append(a["hip"][s0])
        out["knee_swing"].append(a["knee"][l0:s0 + 1].max())
        out["knee_stance"].append(a["knee"][s0:mid + 1].max())
        out["hip_extension"].append(-a["hip"][mid:fi(strike[i + 1]) + 1].min())
        out["hip_toe_off"].append(a["hip"][l1])
        out["ankle_toe_off"].append(a["ankle"][l1])
    return {k: np.array(v) for k, v in out.items()}
