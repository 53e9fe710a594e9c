"""A robot walk that balances by construction: ZMP preview control over a footstep plan (Kajita et al. 2003),
flat swing feet, and the legs solved by the IKAN servo-limb solver on the profile's own actuators.

    footsteps (footsteps.py) -> ZMP reference, rolling heel to toe along each supporting sole -> centre of mass
    by preview control (zmp_preview.py) -> pelvis over it at one height (the cart table) -> soles (swing.py)
    -> leg servo angles (retarget.ik.ServoLimb) -> each swing re-planned in servo angles (joint_space_swing)
    [-> zmp_walk adds the stance hip roll servos' sag under load (servo_sag.py) to the goals sent]

The cart-table CoM is the whole body's, not the pelvis's: the pelvis is placed at the CoM plus the standing
pose's pelvis-to-CoM offset, then corrected once by how far the multi-body CoM of the solved walk (segment masses,
:mod:`.balance`) lands from the plan (the correction is found on every other frame and interpolated: it is
smooth). The standing pose (knees bent ``stance_knee_flexion``, CoM over the middle of the soles) is computed once
per body and parameter set.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rig import Clip
from rig.fk import world_rotations_translations
from rig.rotation import axis_matrix, axis_quat, quat_to_matrix
from robot.actuation import actuator_to_joint_rotations
from robot.profile import Profile

from ..errors import RetargetError
from ..ik import ServoLimb
from .balance import HUMAN_SEGMENTS, feet_margin, support_points
from .balance import zmp as cart_table_zmp
from .footsteps import FootPlan, plan_footsteps, support_margin, zmp_reference
from .joint_swing import joint_space_swing
from .params import GaitTiming
from .path import Path
from .phases import FLAT, LEFT, RIGHT
from .servo_torque import drive_figures
from .swing import FootTrack, foot_tracks
from .zmp_preview import preview_gains, track

LEG_JOINTS = {LEFT: ("l_hip", "l_knee", "l_talocrural"), RIGHT: ("r_hip", "r_knee", "r_talocrural")}
#: the ZMP reference's roll along a supporting sole, as a share of half the step (footsteps.zmp_reference)
ZMP_ROLL = 0.5
FEET = {LEFT: ("l_heel", "l_toe_tip", "l_metatarsophalangeal"), RIGHT: ("r_heel", "r_toe_tip", "r_metatarsophalangeal")}


@dataclass
class ZmpPlan:
    """What the ZMP walker produced for one request (SI units, (F, ...) arrays)."""

    t: np.ndarray
    angles: np.ndarray          # (F, A) actuator angles, rad, profile order
    clip: Clip
    footsteps: FootPlan
    tracks: dict                # leg -> swing.FootTrack
    zmp_ref: np.ndarray         # (F, 2)
    com_plan: np.ndarray        # (F, 2) the preview controller's CoM
    zmp_plan: np.ndarray        # (F, 2) its cart-table ZMP
    planned_margin: np.ndarray  # (F,) of zmp_plan inside the planned soles
    com: np.ndarray             # (F, 3) the solved body's multi-body CoM
    zmp: np.ndarray             # (F, 2) its cart-table ZMP
    margin: np.ndarray          # (F,) of that ZMP inside the clip's soles on the ground
    com_margin: np.ndarray      # (F,) of the CoM's ground point inside them
    ik_ok: np.ndarray           # (F, 2) each leg landed exactly on its target within every limit
    pelvis: np.ndarray          # (F, 3) root positions
    yaw: np.ndarray             # (F,) pelvis heading


class ZmpWalker:
    """The parts of a ZMP walk that depend only on the profile: its two servo legs, feet, mass model and the
    standing pose. Build one per profile (RobotGait does) and plan many walks with it."""

    def __init__(self, profile: Profile, *, stance_knee_flexion: float, foot_width: float,
                 foot_length: float | None = None, step_width: float | None = None):
        sk = profile.skeleton
        self.profile, self.skeleton = profile, sk
        names = [a.name for a in profile.actuators]
        self.legs, self.cols = {}, {}
        for leg, (hip, knee, ankle) in LEG_JOINTS.items():
            try:
                limb = ServoLimb(profile, hip, knee, ankle)
            except RetargetError as e:
                raise RetargetError(f"profile {profile.name!r} cannot walk on its own servos: {e}") from None
            if limb.end_missing > 1:
                raise RetargetError(f"profile {profile.name!r}: the {ankle} needs pitch and roll servos to keep "
                                    f"a flat foot on the ground")
            self.legs[leg] = limb
            self.cols[leg] = np.array([names.index(n) for n in limb.actuator_names])
        self.hip_yaw = all(limb.root_missing == 0 for limb in self.legs.values())
        # what the swing planner weighs (joint_space_swing): each leg's hip and ankle pitch servos (columns within
        # the leg, their axis signs) and every servo's motor figures and speed limit
        self.drive = drive_figures(profile)
        self.vmax = np.array([a.max_velocity for a in profile.actuators])
        self.pitch_cols, self.pitch_sign = {}, {}
        site_names = [st.name for st in sk.sites]
        self.sole_sites = {leg: [site_names.index(n) for n in FEET[leg][:2]] for leg in FEET}
        for leg, joints in LEG_JOINTS.items():
            acts = [profile.actuators[c] for c in self.cols[leg]]
            self.pitch_sign[leg] = np.array([a.axis_sign for a in acts])
            pick = [[i for i, a in enumerate(acts) if a.joint == j and a.axis.lstrip("-") == "x"] for j in joints]
            # one pitch servo on each of hip, knee and ankle: the shaped swing; any other build keeps the trapezoid
            self.pitch_cols[leg] = tuple(p[0] for p in pick) if all(len(p) == 1 for p in pick) else ()
        # every other actuator holds still at its rest angle (clipped into its limits)
        lo, hi = profile.limits
        self.hold = np.clip(np.zeros(len(names)), lo, hi)
        sites = {s.name: sk.centers[s.joint] + s.offset for s in sk.sites}
        self.ground = float(min(sites[FEET[leg][k]][1] for leg in FEET for k in (0, 1)))
        heel, toe = sites[FEET[LEFT][0]], sites[FEET[LEFT][1]]
        sole = 0.5 * (heel + toe)
        self.foot_length = float(foot_length or (toe[2] - heel[2]))
        self.foot_width = float(foot_width)
        self.sole_forward = float(sole[2])
        # between the soles' centres, standing and walking (default: where the skeleton's feet are)
        self.step_width = float(2.0 * abs(sole[0]) if step_width is None else step_width)
        # the ankle in its sole's frame (sole centre on the ground, heading 0): the soles are flat at rest
        self.ankle_rel = {}
        for leg, (h, tt, _) in FEET.items():
            s = 0.5 * (sites[h] + sites[tt])
            s[1] = self.ground
            self.ankle_rel[leg] = sk.centers[sk.index(LEG_JOINTS[leg][2])] - s
        self.leg_length = float(sk.centers[sk.index("l_hip"), 1] - self.ground)
        self._mass_weights()
        self._base_chain()
        self.knee_flexion = float(stance_knee_flexion)
        self._stand()

    # --- body model ------------------------------------------------------------------------------------------
    def _mass_weights(self):
        """Weights (J + S,) of joint and site positions whose sum is the whole-body CoM (balance.HUMAN_SEGMENTS)."""
        sk = self.skeleton
        site_names = [s.name for s in sk.sites]
        w = np.zeros(len(sk) + len(site_names))

        def slot(n):
            if n in sk:
                return sk.index(n)
            return len(sk) + site_names.index(n) if n in site_names else None

        for m, a, b, f in HUMAN_SEGMENTS.values():
            ia, ib = slot(a), slot(b)
            if ia is None or ib is None or m <= 0:
                continue
            w[ia] += m * (1.0 - f)
            w[ib] += m * f
        self.mass_w = w / w.sum()

    def _base_chain(self):
        """The hips' parent joint's transform relative to the root, with every non-leg servo at its hold angle."""
        sk = self.skeleton
        rot = actuator_to_joint_rotations(self.profile, self.hold[None])
        wr, wt = world_rotations_translations(sk, rot, np.zeros((1, 3)))
        self.hold_rotations = rot[0]
        self.hold_matrices = quat_to_matrix(rot[0])
        self.site_joints = np.array([s.joint for s in sk.sites])
        self.site_offsets = np.array([s.offset for s in sk.sites])
        parent = sk.parents[sk.index(LEG_JOINTS[LEFT][0])]
        if sk.parents[sk.index(LEG_JOINTS[RIGHT][0])] != parent:
            raise RetargetError("the hips must share a parent joint to walk")
        self.base_r, self.base_t = wr[0, parent], wt[0, parent]

    def bases(self, root: np.ndarray, yaw: np.ndarray) -> np.ndarray:
        """World transforms (F, 4, 4) of the hips' parent for root positions (F, 3) and headings (F,)."""
        c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
        m, t = self.base_r, self.base_t
        b = np.zeros((len(yaw), 4, 4))
        # R_y(yaw) @ m, row by row (a batched 3x3 product costs more than the arithmetic)
        b[:, 0, :3] = c * m[0] + s * m[2]
        b[:, 1, :3] = m[1]
        b[:, 2, :3] = c * m[2] - s * m[0]
        b[:, 0, 3] = root[:, 0] + c[:, 0] * t[0] + s[:, 0] * t[2]
        b[:, 1, 3] = root[:, 1] + t[1]
        b[:, 2, 3] = root[:, 2] + c[:, 0] * t[2] - s[:, 0] * t[0]
        b[:, 3, 3] = 1.0
        return b

    def ankle_targets(self, leg: int, pose: np.ndarray, height: np.ndarray):
        """World ankle positions (F, 3) and orientations (F, 3, 3) for flat soles at poses (F, 3)."""
        r = axis_matrix(1, pose[:, 2])
        p = r @ self.ankle_rel[leg]
        p[:, 0] += pose[:, 0]
        p[:, 1] += self.ground + height
        p[:, 2] += pose[:, 1]
        return p, r

    def solve(self, root, yaw, tracks, frames=slice(None)):
        """Actuator angles (F, A), per-leg IK success (F, 2) and the legs' local rotations {leg: (F, 3, 4)} for
        the pelvis and soles at ``frames``."""
        root, yaw = root[frames], yaw[frames]
        base = self.bases(root, yaw)
        ang = np.broadcast_to(self.hold, (len(yaw), len(self.hold))).copy()
        ok = np.zeros((len(yaw), 2), bool)
        q = {}
        for leg, limb in self.legs.items():
            tr = tracks[leg]
            p, r = self.ankle_targets(leg, tr.pose[frames], tr.height[frames])
            q[leg], info = limb.solve(p, r, base=base)
            ang[:, self.cols[leg]] = info.actuators
            ok[:, leg] = info.ok
        return ang, ok, q

    def rotations(self, q, yaw) -> np.ndarray:
        """Local rotations (F, J, 4): the legs' from the IK, the root's heading, every other joint held."""
        rot = np.broadcast_to(self.hold_rotations, (len(yaw),) + self.hold_rotations.shape).copy()
        for leg, ql in q.items():
            rot[:, self.legs[leg].joints] = ql
        rot[:, 0] = axis_quat(1, yaw)
        return rot

    def body(self, q, root, yaw):
        """(joint positions (F, J, 3), site positions (F, S, 3), CoM (F, 3)) of the legs' rotations ``q``."""
        mats = np.broadcast_to(self.hold_matrices, (len(yaw),) + self.hold_matrices.shape).copy()
        for leg, ql in q.items():
            mats[:, self.legs[leg].joints] = quat_to_matrix(ql)
        mats[:, 0] = axis_matrix(1, yaw)
        wr, wt = world_rotations_translations(self.skeleton, mats, root)
        sites = wt[:, self.site_joints] + np.einsum("fsab,sb->fsa", wr[:, self.site_joints], self.site_offsets)
        com = np.einsum("k,fki->fi", self.mass_w, np.concatenate([wt, sites], axis=1))
        return wt, sites, com

    # --- the standing pose -----------------------------------------------------------------------------------
    def _stand(self):
        """Root height, the root's offset from the CoM, the CoM height and the CoM's response to the root."""
        place = {leg: np.array([[(0.5 if leg == LEFT else -0.5) * self.step_width, self.sole_forward, 0.0]])
                 for leg in (LEFT, RIGHT)}
        tracks = {leg: FootTrack(place[leg], np.zeros(1), np.full(1, FLAT), np.zeros(1), np.zeros(1))
                  for leg in place}
        root = self.skeleton.centers[0][None].copy()
        target = 0.5 * (place[LEFT][0, :2] + place[RIGHT][0, :2])
        # Newton on the root's ground position: each round solves the root and the root moved 1 cm to the side
        # in one batch, whose CoMs give the error and how far the CoM follows the root (the legs lean, the trunk
        # shifts); that gain also corrects the walk's pelvis later
        d = 0.01
        yaw = np.zeros(2)
        tracks2 = {leg: FootTrack(*(np.repeat(getattr(tr, f), 2, axis=0) for f in ("pose", "height", "state", "u",
                                                                                   "distance")))
                   for leg, tr in tracks.items()}
        for _ in range(8):
            root[0, 1] = self._root_height(root, yaw[:1], tracks)
            pair = np.concatenate([root, root + [[d, 0.0, 0.0]]])
            ang, ok, q = self.solve(pair, yaw, tracks2)
            com = self.body(q, pair, yaw)[2]
            gain = float((com[1, 0] - com[0, 0]) / d)
            err = target - com[0, [0, 2]]
            if np.max(np.abs(err)) < 1e-6:
                break
            root[0, [0, 2]] += err / gain
        if not ok[0].all():
            raise RetargetError(f"profile {self.profile.name!r}: its legs cannot stand with the knees bent "
                                f"{self.knee_flexion:.2f} rad inside the servo limits (walk.stance_knee_flexion)")
        self.root_height = float(root[0, 1])
        self.root_offset = root[0, [0, 2]] - com[0, [0, 2]]
        self.com_height = float(com[0, 1] - self.ground)
        self.com_gain = gain
        self.stand_angles = ang[0]

    def _root_height(self, root, yaw, tracks) -> float:
        """The root height at which the lower hip's leg is bent ``knee_flexion`` (the other a little less)."""
        base = self.bases(root, yaw)
        ys = []
        for leg, limb in self.legs.items():
            ch = limb.chain
            hinge = float(np.clip(ch.phi + self.knee_flexion, ch.hinge_lower, ch.hinge_upper))
            reach = float(ch.distance(hinge))
            hip = base[0, :3, :3] @ limb.root_offset + base[0, :3, 3]
            p, _ = self.ankle_targets(leg, tracks[leg].pose, tracks[leg].height)
            d = p[0] - hip
            h2 = d[0] ** 2 + d[2] ** 2
            if h2 >= reach * reach:
                raise RetargetError(f"profile {self.profile.name!r}: the feet are out of the legs' reach")
            ys.append(root[0, 1] + p[0, 1] + math.sqrt(reach * reach - h2) - hip[1])
        return min(ys)

    # --- a walk ----------------------------------------------------------------------------------------------
    def plan(self, timing: GaitTiming, duration: float, rate: float, *, path: Path | None = None,
             turn: float = 0.0, foot_lift: float | None = None, step_width: float | None = None, preview: float = 1.6,
             max_turn: float = 0.3, t_start: float | None = None, t_settle: float | None = None,
             joint_swing: bool = True, zmp_roll: float = ZMP_ROLL, zmp_margin: float = 0.01,
             swing_shape: str = "torque", torque_share: float = 0.8, shaped_swing: bool = False) -> ZmpPlan:
        """One walk from standing to standing (see the module docstring). ``joint_swing``: each swing leg's servos
        move between their take-off and landing angles (:func:`.joint_swing.joint_space_swing`: a velocity trapezoid,
        or shaped for the servos) rather than following the sole's Cartesian track through the IK. ``zmp_roll``: how
        far the ZMP reference rolls along each supporting sole (:func:`~.footsteps.zmp_reference`), kept
        ``zmp_margin`` m from its ends.
        ``swing_shape``: the soles' Cartesian tracks (:data:`~.swing.SHAPES`). ``torque_share``, ``shaped_swing``:
        how the servo-angle swing is shaped (:func:`.joint_swing.joint_space_swing`)."""
        if turn and not self.hip_yaw:
            raise RetargetError(f"profile {self.profile.name!r} has no hip yaw servos: it cannot turn its feet")
        nf = int(round(duration * rate)) + 1
        t = np.arange(nf) / rate
        tm = timing
        t_start = max(tm.t_step_s, 1.0) if t_start is None else t_start
        t_settle = max(tm.t_step_s, 1.0) if t_settle is None else t_settle
        # a short walk stands for less time (two steps need t_swing + t_step between the standing times)
        room = 0.5 * (duration - tm.t_swing_s - tm.t_step_s) - 1e-6
        if room < max(t_start, t_settle):
            t_start = t_settle = max(room, 0.5 * tm.t_step_s)
        fp = plan_footsteps(tm, duration, path=path, turn=turn,
                            step_width=self.step_width if step_width is None else step_width,
                            sole_forward=self.sole_forward, foot_length=self.foot_length,
                            foot_width=self.foot_width, max_turn=max_turn, t_start=t_start, t_settle=t_settle)
        ref = zmp_reference(fp, t, shift=min(0.5 * t_start, 0.5 * t_settle, max(tm.t_step_s, 0.4)), roll=zmp_roll,
                            margin=zmp_margin)
        gains = preview_gains(1.0 / rate, self.com_height, preview)
        # The preview controller looks ahead, so a CoM held at rest until t = 0 would be kicked hard to catch up
        # with a weight shift it sees coming (its ZMP jumps far out). It runs over a standing lead-in instead and
        # the walk starts where that leaves it: still over the feet, drifting at a few mm/s at most.
        lead = gains.horizon
        com_plan, _, _, zmp_plan = track(gains, np.concatenate([np.repeat(ref[:1], lead, axis=0), ref]))
        com_plan, zmp_plan = com_plan[lead:], zmp_plan[lead:]
        tracks = foot_tracks(fp, t, 0.04 * self.leg_length if foot_lift is None else foot_lift, shape=swing_shape)
        yaw = 0.5 * (tracks[LEFT].pose[:, 2] + tracks[RIGHT].pose[:, 2])
        c, s = np.cos(yaw), np.sin(yaw)
        ox, oz = self.root_offset
        root = np.empty((nf, 3))
        root[:, 0] = com_plan[:, 0] + c * ox + s * oz
        root[:, 1] = self.root_height
        root[:, 2] = com_plan[:, 1] - s * ox + c * oz
        # the legs' own mass moves the body's CoM off the plan: measure it on every other frame (at 25 Hz the swing
        # leg's share aliases), move the pelvis against it (scaled by how much of a pelvis shift reaches the CoM)
        # and solve again
        lift = 0.04 * self.leg_length if foot_lift is None else foot_lift
        swing = dict(lift_m=lift, torque_share=torque_share, shaped=shaped_swing)
        sub = np.arange(0, nf, 2)
        if sub[-1] != nf - 1:
            sub = np.append(sub, nf - 1)
        angles, ok, q = self.solve(root, yaw, tracks)
        if joint_swing:
            angles, q = joint_space_swing(self, angles, tracks, rate, root, yaw, **swing)
        com1 = self.body({leg: ql[sub] for leg, ql in q.items()}, root[sub], yaw[sub])[2]
        for k, axis in ((0, 0), (1, 2)):
            err = np.interp(t, t[sub], com1[:, axis] - com_plan[sub, k])
            root[:, axis] -= err / self.com_gain
        angles, ok, q = self.solve(root, yaw, tracks)
        if joint_swing:
            angles, q = joint_space_swing(self, angles, tracks, rate, root, yaw, **swing)
        pos, sites, com = self.body(q, root, yaw)
        clip = Clip(self.skeleton, self.rotations(q, yaw), root, rate, meta={"generator": "retarget.gait.robot_walk"})
        grounded = {leg: tracks[leg].grounded for leg in tracks}
        poses = {leg: tracks[leg].pose for leg in tracks}
        planned = support_margin(fp, poses, grounded, zmp_plan)
        zmp = cart_table_zmp(com, rate, self.ground)
        pts, on = support_points(clip, self.foot_width, self.ground, positions=pos, sites=sites)
        margin = feet_margin(pts, on, zmp)
        com_margin = feet_margin(pts, on, com[:, [0, 2]])
        return ZmpPlan(t, angles, clip, fp, tracks, ref, com_plan, zmp_plan, planned, com, zmp, margin, com_margin,
                       ok, root, yaw)
