"""The walk generator (seed 7.4): locomotion parameters -> low-level curves -> joint angles -> a rig.Clip.

High level (7.4.2): a :class:`~retarget.gait.params.GaitTiming` (from speed, step length or cadence), the gait
:class:`~retarget.gait.determinants.Determinants`, and a :class:`~retarget.gait.path.Path`.
Low level (7.4.1): footsteps and phases, ankle position splines traversed by their distance curves, pelvis curves
from keyframes, then the hip, knee and ankle angles from :class:`retarget.ik.Limb` (position + orientation);
spine, head and arms are keyframed with Kochanek-Bartels splines.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rig import Clip, Skeleton, humanoid
from rig.rotation import axis_matrix, axis_quat, matrix_to_quat, quat_identity, quat_mul, quat_slerp, quat_to_matrix

from ..errors import RetargetError
from ..ik import Limb
from ..splines import kochanek_bartels
from . import determinants as dt
from .curves import FootGeometry, SwingCurves, ankle_track, foot_pitch
from .determinants import Determinants
from .params import GaitTiming, timing as make_timing
from .path import Path
from .phases import LEFT, RIGHT, SWING, LegPhase, StepPlan, leg_phase, plan_steps

LEGS = {LEFT: ("l_hip", "l_knee", "l_talocrural", "l_metatarsophalangeal", "l_heel", "l_toe_tip"),
        RIGHT: ("r_hip", "r_knee", "r_talocrural", "r_metatarsophalangeal", "r_heel", "r_toe_tip")}


@dataclass
class WalkResult:
    """A generated walk: the clip and everything it was built from (for plots, checks and reports)."""

    clip: Clip
    timing: GaitTiming
    plan: StepPlan
    determinants: Determinants
    path: Path
    curves: dict = field(default_factory=dict)  # named (F,) or (F, 3) arrays: pelvis, ankles, phases ...
    ik_ok: np.ndarray | None = None             # (F, 2) each leg's IK landed exactly on its target


def smooth_upper(x: np.ndarray, half: int) -> np.ndarray:
    """A smooth curve (F,) at or above ``x`` (F,): the running maximum over +-half frames, then the running mean
    over the same window (each mean only averages maxima that already cover the centre frame)."""
    if half < 1 or len(x) < 2:
        return x
    pad = np.pad(x, half, mode="edge")
    win = np.lib.stride_tricks.sliding_window_view(pad, 2 * half + 1)
    dil = np.pad(win.max(axis=1), half, mode="edge")
    return np.lib.stride_tricks.sliding_window_view(dil, 2 * half + 1).mean(axis=1)


class Walker:
    """The parts of a walk that depend only on the skeleton: limbs, foot geometry, leg length. Reuse one to
    generate many walks on the same body."""

    def __init__(self, skeleton: Skeleton, actuated=None):
        """``actuated``: the joints a robot can move (None: all). Keyframed joints outside it stay at rest."""
        for names in LEGS.values():
            for n in names[:4]:
                if n not in skeleton:
                    raise RetargetError(f"walking needs joint {n!r}, which skeleton {skeleton.name!r} lacks")
            for n in names[4:]:
                skeleton.site(n)
        self.skeleton = sk = skeleton
        self.limbs = {leg: Limb(sk, *LEGS[leg][:3]) for leg in LEGS}
        sites = {s.name: sk.centers[s.joint] + s.offset for s in sk.sites}
        self.ground = float(min(sites[LEGS[leg][k]][1] for leg in LEGS for k in (4, 5)))
        self.feet = {leg: FootGeometry(sk.centers[sk.index(LEGS[leg][2])], sk.centers[sk.index(LEGS[leg][3])],
                                       sites[LEGS[leg][4]], sites[LEGS[leg][5]], self.ground) for leg in LEGS}
        self.actuated = None if actuated is None else {sk.names[sk.index(n)] for n in actuated}
        self.root = sk.centers[0].copy()
        self.i_sacro = sk.index("sacroiliac")
        self.sacro_offset = sk.offsets[self.i_sacro]
        self.hip_offset = {leg: sk.centers[sk.index(LEGS[leg][0])] - self.root for leg in LEGS}
        self.leg_length = float(sk.centers[sk.index("l_hip"), 1] - self.ground)
        from .balance import centre_of_mass  # the standing centre of mass sets the cart-table's height
        self.com_height = float(centre_of_mass(Clip.rest(sk))[0, 1] - self.ground)
        self.idx = {n: sk.index(n) for leg in LEGS for n in LEGS[leg][:4]}
        for n in ("vl5", "skullbase", "l_shoulder", "r_shoulder", "l_elbow", "r_elbow"):
            ok = n in sk and (self.actuated is None or sk.names[sk.index(n)] in self.actuated)
            self.idx[n] = sk.index(n) if ok else None

    def reach(self, leg: int, knee: float) -> float:
        """Hip-to-ankle distance (m) with the knee bent ``knee`` rad."""
        return float(self.limbs[leg].chain.distance(np.array(knee)))

    # --- the generator --------------------------------------------------------------------------------------
    def walk(self, timing: GaitTiming, duration: float, rate: float = 100.0, det: Determinants | None = None,
             path: Path | None = None, first: int = RIGHT) -> WalkResult:
        """A walk from standing to standing lasting ``duration`` s, sampled at ``rate`` Hz."""
        det = Determinants() if det is None else det
        path = Path.straight() if path is None else path
        self.rate = rate
        if not rate > 0:
            raise RetargetError(f"frame rate must be positive, got {rate}")
        if not duration > 0:
            raise RetargetError(f"walk duration must be positive, got {duration} s")
        plan = plan_steps(timing, duration, first)
        self._cache = {}
        nf = int(round(duration * rate)) + 1
        t = np.arange(nf) / rate
        w_all = dt.ramp_weights(plan)
        # The plantar-flexion determinant is a joint angle, but the foot's pitch on the ground is that angle plus
        # the shank's lean, which the IK decides: a first pass solves the lift-off frames only, the second uses
        # the corrected pitch.
        lift_pitch = {leg: (det.toe_off_plantarflexion + det.toe_off_shank_guess) * w_all[plan.leg == leg]
                      for leg in LEGS}
        lift_frames = {leg: np.clip(np.round(plan.of_leg(leg)[0] * rate).astype(int), 0, nf - 1) for leg in LEGS}
        if det.flat_foot:
            lift_pitch = {leg: np.zeros(int(np.sum(plan.leg == leg))) for leg in LEGS}
        lead = None
        for final in (False, True):
            feet = {leg: self._foot(plan, leg, t, det, path, lift_pitch[leg], w_all[plan.leg == leg]) for leg in LEGS}
            pel = self._pelvis(plan, t, det, path, feet, lead)
            lead = pel["lead"]
            if final or det.flat_foot:
                break
            for leg in LEGS:
                k = lift_frames[leg]
                _, info = self.limbs[leg].solve(feet[leg]["ankle"][k], feet[leg]["rot"][k], base=pel["base"][k],
                                                reference=self._knee_reference(leg, feet, pel, k))
                err = det.toe_off_plantarflexion * w_all[plan.leg == leg] - info.angles[:, 2, 0]
                lift_pitch[leg] = np.clip(lift_pitch[leg] + err, 0.0, np.radians(80.0))
        return self._assemble(plan, t, rate, det, path, feet, pel)

    def _knee_reference(self, leg, feet, pel, k=slice(None)):
        """Points (N, 3) the knee should bend towards: ahead of the leg along the foot's heading."""
        hip = pel["root"][k] + np.einsum("fij,j->fi", pel["r_root"][k], self.hip_offset[leg])
        fwd = feet[leg]["rot"][k][:, :, 2].copy()
        fwd[:, 1] = 0.0
        fwd /= np.linalg.norm(fwd, axis=1, keepdims=True)
        return 0.5 * (hip + feet[leg]["ankle"][k]) + 0.5 * self.leg_length * fwd

    def _foot(self, plan, leg, t, det, path, lift_pitch, w):
        foot = self.feet[leg]
        strike_pitch = (0.0 if det.flat_foot else det.heel_strike_pitch) * w
        ph = self._cache.get(("phase", leg))
        if ph is None:
            ph = self._cache[("phase", leg)] = leg_phase(plan, leg, t)
        pitch = foot_pitch(plan, leg, t, lift_pitch, strike_pitch)
        _, _, start, end = plan.of_leg(leg)
        swings = SwingCurves(foot, start, end, lift_pitch, strike_pitch,
                             det.apex_fraction * self.leg_length * (0.4 + 0.6 * w), det.apex_at)
        dist, height = ankle_track(plan, leg, ph, foot, pitch, swings, det.velocity_ramp)
        ankle, rot = self._place_foot(path, ph, foot, dist, height, pitch)
        # a swinging foot pitched toe-up just before the strike (or toe-down after lift-off) must not dip into the
        # floor between frames: raise the ankle, smoothly, by any shortfall of its lowest point
        sw = ph.state == SWING
        heel = ankle + np.einsum("fij,j->fi", rot, foot.heel - foot.ankle)
        ball = ankle + np.einsum("fij,j->fi", rot, foot.ball - foot.ankle)
        low = np.minimum(heel[:, 1], ball[:, 1]) - self.ground
        short = np.where(sw, np.maximum(-low, 0.0), 0.0)
        if short.any():
            lift = smooth_upper(short, max(1, int(round(0.02 * self.rate))))
            ankle[:, 1] += np.where(sw, lift, 0.0)
            height = height + np.where(sw, lift, 0.0)
        return {"phase": ph, "pitch": pitch, "distance": dist, "height": height, "ankle": ankle, "rot": rot,
                "swings": swings}

    def _pelvis(self, plan, t, det, path, feet, lead=None):
        tm = plan.timing
        nf = len(t)
        # lead (front ankle ahead of the pelvis at each strike): the one that lets the pelvis ride highest
        unit = tm.step_length_m + tm.speed_mps * tm.t_ds_s
        leads = np.linspace(0.2, 0.6, 17) * unit
        if "s0" not in self._cache:  # the same in both passes: keyframed curves that do not depend on the feet
            s0 = dt.pelvis_distance(plan, t, 0.0)
            c = self._cache
            c["s0"], c["g"] = s0, s0 - dt.pelvis_distance(plan, t, 1.0)  # s_p is linear in the lead
            c["yaw"] = dt.pelvic_rotation(plan, t, det.pelvic_rotation)
            c["roll"] = dt.pelvic_tilt(plan, t, det.pelvic_tilt)
            if det.zmp_lateral is None:
                c["lat"] = dt.lateral_displacement(plan, t, det.lateral_fraction * self.leg_length, det.lateral_hold)
            else:
                c["lat"] = dt.zmp_lateral_displacement(plan, t, abs(self.feet[LEFT].ankle[0] - self.root[0]),
                                                       det.zmp_lateral, self.com_height, self.rate)
        s0, g, yaw, roll, lat = (self._cache[k] for k in ("s0", "g", "yaw", "roll", "lat"))
        if lead is not None:
            pass
        elif det.lead_fraction is None:
            # searched on every few frames of the middle of the walk (the steady gait decides it)
            k = np.arange(int(0.3 * nf), int(0.7 * nf) + 1, max(1, int(round(0.02 * self.rate))))
            cand = s0[None, k] - leads[:, None] * g[None, k]
            sub = {leg: {"ankle": feet[leg]["ankle"][k], "state": feet[leg]["phase"].state[k]} for leg in LEGS}
            ymax = self._ymax(path, cand, yaw[k], roll[k], lat[k], det, sub, rotations=False)[0]
            lead = leads[int(np.argmax(ymax.min(axis=1)))]
        else:
            lead = det.lead_fraction * unit
        s_p = s0 - lead * g
        sub = {leg: {"ankle": feet[leg]["ankle"], "state": feet[leg]["phase"].state} for leg in LEGS}
        ymax, root0, r_root = self._ymax(path, s_p[None], yaw, roll, lat, det, sub)
        y = self._pelvis_height(plan, t, det, feet, ymax[0], root0[0], r_root[0])
        root = root0[0].copy()
        root[:, 1] = y
        base = np.zeros((nf, 4, 4))
        base[:, :3, :3] = r_root[0]
        base[:, :3, 3] = root + np.einsum("fij,j->fi", r_root[0], self.sacro_offset)
        base[:, 3, 3] = 1.0
        return {"root": root, "r_root": r_root[0], "base": base, "distance": s_p, "yaw": yaw, "roll": roll,
                "heading": path.heading(s_p),
                "lateral": lat, "lead": lead, "ymax": ymax[0]}

    def _ymax(self, path, s_p, yaw, roll, lat, det, feet, rotations: bool = True):
        """For candidate pelvis distance curves (C, F): the highest root (C, F) both legs reach, the root at
        height 0 (C, F, 3) and (with ``rotations``) the root rotations (C, F, 3, 3). ``feet``: per leg the ankle
        targets (F, 3) and phase states (F,)."""
        psi = path.heading(s_p)
        c, s = np.cos(psi), np.sin(psi)
        g = path.point(s_p, 0.0, 0.0)
        rz = self.root[2]
        root0 = g + np.stack([c * lat + s * rz, np.zeros_like(c), -s * lat + c * rz], -1)
        r_root = None
        if rotations:
            r_root = axis_matrix(1, psi + yaw) @ axis_matrix(2, roll) @ axis_matrix(0, det.pelvis_pitch)
        cy, sy = np.cos(psi + yaw), np.sin(psi + yaw)
        cr, sr = np.cos(roll), np.sin(roll)
        cp, sp = np.cos(det.pelvis_pitch), np.sin(det.pelvis_pitch)
        ymax = np.full(s_p.shape, np.inf)
        for leg in LEGS:
            h = self.hip_offset[leg]
            # R_y(psi + yaw) R_z(roll) R_x(pitch) h, written out: the search runs it for many candidates
            x1, y1, z1 = h[0], cp * h[1] - sp * h[2], sp * h[1] + cp * h[2]
            x2, y2 = cr * x1 - sr * y1, sr * x1 + cr * y1
            hx, hz = cy * x2 + sy * z1, -sy * x2 + cy * z1
            a = feet[leg]["ankle"]
            dx, dz = a[:, 0] - root0[..., 0] - hx, a[:, 2] - root0[..., 2] - hz
            dy = a[:, 1] - y2
            h2 = dx * dx + dz * dz
            # a swinging leg may straighten fully (terminal swing); a stance leg keeps a little bend
            r = np.where(feet[leg]["state"] == SWING, self.reach(leg, 0.0),
                         self.reach(leg, det.heel_strike_knee_flexion))
            yl = np.where(h2 < r * r, dy + np.sqrt(np.maximum(r * r - h2, 0.0)), dy)
            ymax = np.minimum(ymax, yl)
        return ymax, root0, r_root

    def _pelvis_height(self, plan, t, det, feet, ymax, root0, r_root):
        """Root height (F,) m: crests where the stance knee bends ``stance_knee_flexion``, troughs where the legs'
        reach allows in double support, never higher than either leg can reach (compass gait)."""
        nf = len(t)
        fi = lambda tt: np.clip(np.round(np.asarray(tt) * (nf - 1) / t[-1]).astype(int), 0, nf - 1)  # noqa: E731
        if plan.timing.t_ds_s <= 0:
            return self._running_height(plan, t, det, ymax, fi)
        mid = fi(plan.lift + 0.5 * (plan.strike - plan.lift))
        stance_leg = 1 - plan.leg
        y_mid = np.empty(plan.steps)
        for leg in LEGS:
            m = stance_leg == leg
            k = mid[m]
            hip0 = root0[k] + np.einsum("fij,j->fi", r_root[k], self.hip_offset[leg])
            d = feet[leg]["ankle"][k] - hip0
            r = self.reach(leg, det.stance_knee_flexion)
            y_mid[m] = d[:, 1] + np.sqrt(np.maximum(r * r - d[:, 0] ** 2 - d[:, 2] ** 2, 0.0))
        y_mid = np.minimum(y_mid, ymax[mid])
        ds_a = fi(plan.strike)
        ds_b = fi(np.concatenate([plan.lift[1:], [plan.t_end]]))
        y_ds = np.array([ymax[a:b + 1].min() for a, b in zip(ds_a, ds_b)])  # one per step, not per frame
        stand = min(self.reach(leg, det.stand_knee_flexion) for leg in LEGS)
        rest_gap = self.root[1] - self.feet[LEFT].ankle[1]  # root above the ankle at rest, legs straight
        y_stand = self.feet[LEFT].ankle[1] + rest_gap - (self.reach(LEFT, 0.0) - stand)
        y_stand = min(y_stand, float(ymax[0]), float(ymax[-1]))
        y_first = float(ymax[:fi(plan.lift[0]) + 1].min())
        if not det.compass_gait:
            flat = min(y_mid.min(), y_ds.min())
            y_mid[:], y_ds[:] = flat, flat
        times = np.concatenate([[0.0, 0.5 * plan.lift[0]], t[mid], 0.5 * (t[ds_a] + t[ds_b])[:-1], [plan.t_end]])
        vals = np.concatenate([[y_stand, min(y_stand, y_first)], y_mid, y_ds[:-1], [y_stand]])
        order = np.argsort(times, kind="stable")
        times, vals = times[order], vals[order]
        keep = np.concatenate([[True], np.diff(times) > 1e-9])
        y = kochanek_bartels(times[keep], vals[keep], t, end_tangent="zero")
        # lower the curve smoothly wherever it would overreach (a plain clamp would kink it: ZMP spikes)
        over = np.maximum(y - ymax, 0.0)
        y = y - smooth_upper(over, max(1, int(round(0.05 * self.rate))))
        return np.minimum(y, ymax)

    def _running_height(self, plan, t, det, ymax, fi):
        """Root height (F,) of a run: ballistic over each flight (apex g t_f^2 / 8 above take-off), lowest at
        mid-stance where the stance knee gives, legs near straight at strike and take-off."""
        tm = plan.timing
        t_f = -tm.t_ds_s
        contact = fi(np.concatenate([plan.lift, plan.strike]))
        y_c = float(ymax[contact].min())
        apex = y_c + 9.81 * t_f ** 2 / 8.0
        nxt = np.concatenate([plan.lift[1:], [plan.t_end]])
        flight_mid = 0.5 * (nxt[:-1] + plan.strike[:-1])
        stance_mid = 0.5 * (plan.strike[:-2] + plan.lift[2:])
        drop = y_c - (self.root[1] - (self.reach(LEFT, 0.0) - self.reach(LEFT, det.stance_knee_flexion)))
        drop = max(drop, 0.03 * self.leg_length)
        stand = self.root[1] - (self.reach(LEFT, 0.0) - self.reach(LEFT, det.stand_knee_flexion))
        w = dt.ramp_weights(plan)
        times = np.concatenate([[0.0], plan.lift, plan.strike, flight_mid, stance_mid, [plan.t_end]])
        vals = np.concatenate([[min(stand, y_c)], np.full(2 * plan.steps, y_c), y_c + (apex - y_c) * w[1:],
                               y_c - drop * w[1:-1], [min(stand, y_c)]])
        order = np.argsort(times, kind="stable")
        times, vals = times[order], vals[order]
        keep = np.concatenate([[True], np.diff(times) > 1e-9])
        y = kochanek_bartels(times[keep], vals[keep], t, end_tangent="zero")
        over = np.maximum(y - ymax, 0.0)
        y = y - smooth_upper(over, max(1, int(round(0.03 * self.rate))))
        return np.minimum(y, ymax)

    def _assemble(self, plan, t, rate, det, path, feet, pel):
        sk = self.skeleton
        nf = len(t)
        rot = quat_identity(nf, len(sk))
        rot[:, 0] = quat_mul(quat_mul(axis_quat(1, pel["heading"] + pel["yaw"]), axis_quat(2, pel["roll"])),
                             axis_quat(0, np.full(nf, det.pelvis_pitch)))
        ok = np.zeros((nf, 2), bool)
        curves = {"t": t, "pelvis": pel["root"], "pelvis_distance": pel["distance"], "pelvic_rotation": pel["yaw"],
                  "pelvic_tilt": pel["roll"], "lateral": pel["lateral"]}
        for leg in LEGS:
            f = feet[leg]
            q, ok[:, leg] = self._solve_leg(leg, f, feet, pel)
            names = LEGS[leg]
            # mid-swing the ankle goes back to neutral in joint space (keyframed, seed 7.4.1) instead of holding a
            # ground-frame pitch; at lift-off and strike it meets the ground-frame foot again. Early in the swing a
            # neutral ankle under a shank still leaning back would stub the toe: take the most neutral blend
            # that keeps the foot above the ground.
            q[:, 2] = self._swing_ankle(leg, f, pel, q)
            for k in range(3):
                rot[:, self.idx[names[k]]] = q[:, k]
            if self.actuated is None or names[3] in self.actuated:
                rot[:, self.idx[names[3]]] = axis_quat(0, -np.maximum(f["pitch"], 0.0))  # toes stay flat
            side = "l" if leg == LEFT else "r"
            curves.update({f"{side}_ankle_distance": f["distance"], f"{side}_ankle_height": f["height"],
                           f"{side}_pitch": f["pitch"], f"{side}_state": f["phase"].state, f"{side}_ankle": f["ankle"]})
        self._upper_body(rot, plan, t, det, pel["yaw"], pel["roll"])
        clip = Clip(sk, rot, pel["root"], rate, meta={"generator": "retarget.gait.walk"})
        return WalkResult(clip, plan.timing, plan, det, path, curves, ok)

    def _solve_leg(self, leg, f, feet, pel):
        """Hip, knee and ankle rotations (F, 3, 4) from the IK and whether each frame landed exactly (F,).

        Stance frames: position + orientation (the foot lies on the ground). Swing frames: position only with the
        knee towards the foot's heading, so the knee's swivel never jumps to satisfy an ankle limit; the ankle then
        takes the ground-frame foot orientation relative to the shank."""
        limb = self.limbs[leg]
        sw = f["phase"].state == SWING
        ref = self._knee_reference(leg, feet, pel)
        q = np.empty((len(sw), 3, 4))
        ok = np.zeros(len(sw), bool)
        st = ~sw
        if st.any():
            q[st], info = limb.solve(f["ankle"][st], f["rot"][st], base=pel["base"][st], reference=ref[st])
            ok[st] = info.ok
        if sw.any():
            qs, info = limb.solve(f["ankle"][sw], base=pel["base"][sw], reference=ref[sw])
            shank = limb.forward_transforms(qs, pel["base"][sw])[:, 1, :3, :3]
            qs[:, 2] = matrix_to_quat(np.swapaxes(shank, -1, -2) @ f["rot"][sw])
            q[sw] = qs
            ok[sw] = info.ok
        return q, ok

    def _swing_ankle(self, leg, f, pel, q):
        """Ankle local rotations (F, 4): the IK's ground-frame foot in stance, blended toward neutral in swing."""
        ph = f["phase"]
        out = q[:, 2].copy()
        sw = np.flatnonzero(ph.state == SWING)
        if len(sw) == 0:
            return out
        bump = np.sin(np.pi * ph.u[sw]) ** 2
        qs = q[sw]
        shank_y = self.limbs[leg].forward_transforms(qs, pel["base"][sw])[:, 1, 1, :3]  # the shank's up row
        foot = self.feet[leg]
        toe_rel = foot.toe - foot.ball
        ball_rel, heel_rel = foot.ball - foot.ankle, foot.heel - foot.ankle
        toe_rot = axis_matrix(0, -np.maximum(f["pitch"][sw], 0.0))
        ay = f["ankle"][sw, 1] - self.ground
        clearance = 0.02 * self.leg_length
        neutral = np.array([1.0, 0.0, 0.0, 0.0])
        feasible = np.zeros(len(sw))
        for share in np.linspace(0.0, 1.0, 6)[1:]:  # the most neutral blend that keeps the foot clear of the ground
            r = quat_to_matrix(quat_slerp(qs[:, 2], neutral, bump * share))
            row = np.einsum("fj,fjk->fk", shank_y, r)  # world height row of the foot
            ball = ay + row @ ball_rel
            toe = ball + np.einsum("fk,fkl,l->f", row, toe_rot, toe_rel)
            heel = ay + row @ heel_rel
            low = np.minimum(np.minimum(toe, heel), ball)
            feasible = np.where(low >= clearance, share, feasible)
        full = np.zeros(len(q))
        full[sw] = feasible
        # a smooth share that never exceeds the feasible one (erode, then average over the same window)
        share = -smooth_upper(-full, max(1, int(round(0.04 * self.rate))))[sw]
        out[sw] = quat_slerp(qs[:, 2], neutral, bump * share)
        return out

    def _place_foot(self, path: Path, ph: LegPhase, foot: FootGeometry, dist, height, pitch):
        """World ankle positions (F, 3) and foot orientations (F, 3, 3) from the ankle's path distance and height.
        A stance foot is placed in the ground frame of its anchor so it stays put on a curved path too."""
        stance = ph.state != SWING
        # stance: the foot's own ground frame, the ankle offset within it; swing: the frame travels with the ankle
        delta = np.where(stance, dist - ph.anchor, 0.0)
        frame_d = np.where(stance, ph.anchor, dist)
        psi = path.heading(frame_d)
        g = path.point(frame_d, 0.0, 0.0)
        c, s = np.cos(psi), np.sin(psi)
        lz = foot.ankle[2] + delta
        ankle = g + np.stack([c * foot.ankle[0] + s * lz, height, -s * foot.ankle[0] + c * lz], -1)
        r = axis_matrix(1, psi) @ axis_matrix(0, pitch)
        return ankle, r

    def _upper_body(self, rot, plan, t, det, yaw, roll):
        """Spine, head and arms: keyframed, interpolated with Kochanek-Bartels splines."""
        i = self.idx
        k = det.trunk_counter_rotation
        if i["vl5"] is not None:
            rot[:, i["vl5"]] = quat_mul(quat_mul(axis_quat(0, np.full(len(t), -det.pelvis_pitch)), axis_quat(2, -roll)),
                                        axis_quat(1, -k * yaw))
        if i["skullbase"] is not None:
            rot[:, i["skullbase"]] = axis_quat(1, -(1.0 - k) * yaw)
        arms = dt.arm_swing(plan, t, det)
        for name, ang in arms.items():
            if i[name] is not None:
                rot[:, i[name]] = axis_quat(0, ang)


def walk(*, height: float = 1.75, skeleton: Skeleton | None = None, speed=None, step_length=None, cadence=None,
         t_ds=None, duration: float = 10.0, rate: float = 100.0, determinants: Determinants | None = None,
         path: Path | None = None) -> WalkResult:
    """A human walk: one of ``speed`` (m/s), ``step_length`` (m) or ``cadence`` (steps/min) and the rest follow
    (eqs. 7.16-7.21) for a body of ``height`` m (the built-in H-Anim LOA 1 humanoid unless ``skeleton``)."""
    sk = humanoid(1, height) if skeleton is None else skeleton
    tm = make_timing(sk.height, speed=speed, step_length=step_length, cadence=cadence, t_ds=t_ds)
    return Walker(sk).walk(tm, duration, rate, determinants, path)
