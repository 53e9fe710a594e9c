"""Robot mode: a profile's walk, inside its joint position and velocity limits and balanced.

Two generators, chosen by ``[walk] generator`` (default ``"zmp"``):

- ``zmp`` (:mod:`.robot_walk`): ZMP preview control over a footstep plan, flat swing feet, the legs solved on the
  profile's own servos; balanced by construction (the planned ZMP stays on the soles with ``zmp_margin``).
- ``froude``: the seed's human walk generator scaled to the robot's body, balanced by a search over the lateral
  pelvic displacement (kept for comparison).

Both take their cadence and step length from the same relations:

Dynamic similarity (Alexander): walks of legs of length L are alike at equal Froude number v^2 / (g L), so
cadence scales with sqrt(g / L) and lengths with L. A robot of leg length L_r walking like a person of leg length
L_h at cadence f_h takes ``f_r = f_h * sqrt(L_h / L_r)`` steps/min and keeps the double-support share that
eq. 7.21 gives at f_h. Its steps are the human relation (7.17) scaled by L_r / L_h and by ``step_scale`` (small
feet need short steps to keep the ZMP on them): the effective height in 7.17 is
``H_eff = step_scale * H_h * (L_r / L_h) ** 1.5``.

Gait defaults come from the profile's ``[walk]`` table::

    [walk]
    human_cadence = 110        # steps/min of the person the robot walks like (its cadence is Froude-scaled)
    step_scale = 0.25          # share of the Froude-scaled human step length
    foot_width = 0.04          # m, sole width for the support polygon
    zmp_margin = 0.01          # m, the least margin of the ZMP inside the soles
    stance_knee_flexion = 0.75 # rad, anatomical (0 = straight leg); robots walk crouched
    double_support = 0.1       # zmp: share of each step with both feet down
    foot_lift = 0.01           # zmp: m, swing height
    [walk.determinants]        # froude: any Determinants field, e.g. arm_swing = 0.2

A walk that would turn a servo faster than its ``max_velocity`` is slowed (lower cadence, the step following
the relation, or kept where the step length was asked for) and says so in ``notes``; one that cannot be slowed
enough, or that would drive a servo past its limits, is refused with a RetargetError before anything is sent.
"""
from __future__ import annotations

import math
from dataclasses import replace
from functools import cached_property

import numpy as np

from rig import humanoid
from robot.actuation import joint_to_actuator_angles
from robot.profile import Profile

from ..errors import RetargetError
from ..stabilizer import KEYS as STABILIZER_KEYS
from .balance import zmp_margin
from .determinants import Determinants
from .params import MAX_CADENCE, GaitTiming, ds_fraction_of_cycle, rescaled as _scaled, timing
from .path import Path
from .robot_result import RobotWalk
from .walk import Walker, WalkResult

HUMAN_HEIGHT = 1.75
HUMAN_LEG = float(humanoid(1, HUMAN_HEIGHT).centers[humanoid(1).index("l_hip"), 1])

DEFAULTS = {"generator": "zmp", "human_cadence": 110.0, "step_scale": 0.25, "foot_width": None,
            "foot_length": None, "zmp_margin": 0.01, "stance_knee_flexion": math.radians(48.0),
            "double_support": 0.1, "foot_lift": None, "step_width": None, "preview": 1.6, "max_turn": 0.3,
            "stand_time": 1.0, "torque_share": 0.8,
            "shaped_swing": None}   # None: the zmp generator's default (zmp_walk.SHAPED_SWING)
#: a walk the servos slow below this share of the speed asked is planned again with the profile's [walk.fast]
#: settings (a few percent slower keeps the [walk] ones: on the shipped humanoid they hold the centre of pressure
#: further inside the soles at every speed they walk, and [walk.fast] at 0.15 m/s, 183 steps/min, reached 5 mm of
#: the edge: benchmarks/RESULTS.md, session 8)
FAST_BELOW = 0.9
#: a robot's feet do not roll and its spine does not counter-rotate; these replace the human defaults
#: (ZMP walkers keep the pelvis at one height on bent knees: the compass gait's bobbing costs knee speed).
#: Knee angles are anatomical: 43 deg is the H-Anim rest bend (18 deg) plus 25 deg of servo travel.
ROBOT_DETERMINANTS = dict(flat_foot=True, compass_gait=False, pelvic_rotation=math.radians(2.0),
                          pelvic_tilt=math.radians(0.0), heel_strike_knee_flexion=math.radians(43.0),
                          stand_knee_flexion=math.radians(43.0), stance_knee_at=0.5, trunk_counter_rotation=0.0,
                          apex_fraction=0.08,
                          apex_at=0.5, arm_swing=math.radians(8.0), elbow_flexion=math.radians(20.0), elbow_swing=0.0,
                          lateral_hold=0.6, lead_fraction=0.5, velocity_ramp=0.4, zmp_lateral=1.0,
                          pelvis_pitch=0.0)


def walk_as_set(profile: Profile) -> Profile:
    """``profile`` without its ``[walk.fast]`` table: its walk as its own [walk] settings plan it, never switched."""
    return replace(profile, walk={k: v for k, v in profile.walk.items() if k != "fast"})


class RobotGait:
    """A profile's walking body: leg length, Froude-scaled relations, limits and the balance search."""

    def __init__(self, profile: Profile):
        self.profile = profile
        if profile.kind != "humanoid":
            raise RetargetError(f"profile {profile.name!r} is a {profile.kind}, not a humanoid: it cannot walk")
        raw = dict(profile.walk or profile.section("walk"))
        self.extra = raw.pop("determinants", {}) or {}
        self.fast = dict(raw.pop("fast", {}) or {})    # [walk.fast]: see walk()
        for key in STABILIZER_KEYS:     # the drive's balance stabiliser's (retarget.stabilizer), not the gait's
            raw.pop(key, None)
        unknown = sorted(set(raw) - set(DEFAULTS))
        if unknown:
            raise RetargetError(f"profile {profile.name!r}: unknown [walk] keys {', '.join(unknown)} "
                                f"(known: {', '.join(DEFAULTS)})")
        self.cfg = {**DEFAULTS, **raw}
        sk = profile.skeleton
        feet = [s for s in sk.sites if s.name in ("l_heel", "l_toe_tip", "r_heel", "r_toe_tip")]
        if len(feet) < 4 or "l_hip" not in sk:
            raise RetargetError(f"profile {profile.name!r}: walking needs hips and the heel and toe-tip sites of "
                                f"both feet, which skeleton {sk.name!r} lacks")
        self.ground = float(min((sk.centers[f.joint] + f.offset)[1] for f in feet))
        self.leg = float(sk.centers[sk.index("l_hip"), 1] - self.ground)
        self.ratio = self.leg / HUMAN_LEG
        heel = next(sk.centers[f.joint] + f.offset for f in feet if f.name == "l_heel")
        toe = next(sk.centers[f.joint] + f.offset for f in feet if f.name == "l_toe_tip")
        self.foot_length = float(self.cfg["foot_length"] or (toe[2] - heel[2]))
        self.foot_width = float(self.cfg["foot_width"] or 0.4 * self.foot_length)

    @cached_property
    def walker(self) -> Walker:
        """The froude generator's body (built on first use: the zmp walk does not need it)."""
        joints = {a.joint for a in self.profile.actuators}
        # the IK and the pelvis's reach must keep to the servo's travel, not only to the skeleton's knee
        knees = [(a.lower, a.upper) if a.axis == "x" else (-a.upper, -a.lower) for a in self.profile.actuators
                 if a.joint in ("l_knee", "r_knee") and a.axis in ("x", "-x")]
        knee_limits = (max(k[0] for k in knees), min(k[1] for k in knees)) if knees else None
        return Walker(self.profile.skeleton, actuated=joints, knee_limits=knee_limits)

    @cached_property
    def determinants(self) -> Determinants:
        det = {**ROBOT_DETERMINANTS, "stance_knee_flexion": float(self.cfg["stance_knee_flexion"])}
        return Determinants().with_(**det).with_(**self.extra)

    @cached_property
    def zmp(self):
        """The zmp generator's body (:class:`~.robot_walk.ZmpWalker`), shared between gaits of the same body."""
        from .zmp_walk import zmp_walker
        sw = self.cfg["step_width"]
        return zmp_walker(self.profile, float(self.cfg["stance_knee_flexion"]), self.foot_width, self.foot_length,
                          None if sw is None else float(sw))

    @property
    def froude_cadence(self) -> float:
        """steps/min: the human reference cadence scaled to this leg length."""
        return float(self.cfg["human_cadence"]) / math.sqrt(self.ratio)

    def timing(self, *, speed=None, step_length=None, cadence=None, t_ds=None, ds_scale: float = 1.0) -> GaitTiming:
        """The gait from one of speed (m/s), step length (m) or cadence (steps/min); default the Froude cadence."""
        h_eff = float(self.cfg["step_scale"]) * HUMAN_HEIGHT * self.ratio ** 1.5
        if speed is None and step_length is None and cadence is None:
            cadence = self.froude_cadence
        probe = timing(h_eff, speed=speed, step_length=step_length, cadence=cadence, t_ds=t_ds,
                       ds_fraction=0.2, max_cadence=MAX_CADENCE / math.sqrt(self.ratio))
        f_h = probe.cadence_spm * math.sqrt(self.ratio)  # the person this robot walks like
        ds = ds_fraction_of_cycle(f_h) * ds_scale
        return timing(h_eff, cadence=probe.cadence_spm, t_ds=t_ds, ds_fraction=min(ds, 0.45),
                      max_cadence=MAX_CADENCE / math.sqrt(self.ratio))

    # --- checks ---------------------------------------------------------------------------------------------
    def limits(self, result: WalkResult):
        """Actuator angles (F, A) and the worst position margin and velocity ratio over the walk."""
        acts = self.profile.actuators
        ang = joint_to_actuator_angles(self.profile, result.clip.rotations)
        lo, hi = self.profile.limits
        inside = np.minimum(ang - lo, hi - ang).min(axis=0)
        rate = np.abs(np.diff(ang, axis=0)).max(axis=0) * result.clip.rate if len(ang) > 1 else np.zeros(len(acts))
        vmax = np.array([a.max_velocity for a in acts])
        kp, kv = int(np.argmin(inside)), int(np.argmax(rate / vmax))
        return ang, (acts[kp].name, float(inside[kp])), (acts[kv].name, float(rate[kv] / vmax[kv]))

    def margin(self, result: WalkResult) -> dict:
        return zmp_margin(result.clip, self.foot_width, self.ground)

    # --- the generator --------------------------------------------------------------------------------------
    def walk(self, *, speed=None, step_length=None, cadence=None, t_ds=None, duration: float = 10.0,
             rate: float | None = None, path: Path | None = None, balance: bool = True,
             determinants: Determinants | None = None, turn: float | None = None,
             generator: str | None = None) -> RobotWalk:
        """A balanced robot walk inside the profile's limits, or a RetargetError saying which limit stops it.

        speed (m/s), step_length (m) or cadence (steps/min): at most one (default the Froude cadence)
        t_ds     one double support, s (default ``[walk] double_support`` of a step for zmp)
        path     the ground path (straight ahead by default; :meth:`Path.arc` turns on an arc)
        turn     rad to turn in place (+ left), stepping on the spot (zmp only)
        generator  "zmp" or "froude" (default ``[walk] generator``); ``balance`` and ``determinants`` are the
                   froude generator's
        """
        gen = self.cfg["generator"] if generator is None else generator
        if gen == "zmp":
            from .zmp_walk import zmp_robot_walk
            rw = zmp_robot_walk(self, speed=speed, step_length=step_length, cadence=cadence, t_ds=t_ds,
                                duration=duration, rate=rate, path=path, turn=turn)
            if self.fast and speed is not None and not turn and rw.result.timing.speed_mps < FAST_BELOW * speed:
                return self._faster(rw, speed=speed, t_ds=t_ds, duration=duration, rate=rate, path=path)
            return rw
        if gen != "froude":
            raise RetargetError(f"unknown walk generator {gen!r} (zmp, froude)")
        if turn:
            raise RetargetError("a turn in place needs the zmp walk generator")
        return self._froude_walk(speed=speed, step_length=step_length, cadence=cadence, t_ds=t_ds,
                                 duration=duration, rate=rate, path=path, balance=balance, determinants=determinants)

    def _faster(self, rw: RobotWalk, *, speed, t_ds, duration, rate, path) -> RobotWalk:
        """``rw``, slowed for the servos below FAST_BELOW of ``speed``, planned again with the profile's
        ``[walk.fast]`` settings (the shipped humanoid's: a deeper crouch, the swing shaped for the servos, the
        stabiliser's knee share): the faster of the two, the other's speed in a note. The walk carries the profile
        it was planned with (``RobotWalk.profile``): the drive's stabiliser takes its settings from it."""
        plain = walk_as_set(self.profile)
        fast = replace(plain, walk={**plain.walk, **self.fast})
        keys = ", ".join(f"{k} = {str(v).lower() if isinstance(v, bool) else v}" for k, v in self.fast.items())
        was = rw.result.timing.speed_mps
        try:
            other = RobotGait(fast).walk(speed=speed, t_ds=t_ds, duration=duration, rate=rate, path=path)
        except RetargetError as e:
            rw.notes.append(f"[walk.fast] ({keys}) does not walk it either: {e}")
            return rw
        now = other.result.timing.speed_mps
        if now <= was + 1e-9:
            rw.notes.append(f"[walk.fast] ({keys}) walks it no faster ({now:.3f} m/s)")
            return rw
        other.notes.insert(0, f"as set, the servos slow this walk to {was:.3f} m/s: walking it with [walk.fast] "
                              f"({keys}) instead")
        return other

    def _froude_walk(self, *, speed, step_length, cadence, t_ds, duration, rate, path, balance,
                     determinants) -> RobotWalk:
        """The froude generator. The balance search tries lateral pelvic displacements (how far and how long the
        pelvis sits over each stance foot) and, if none keeps the ZMP margin, longer double support; it keeps the
        best margin."""
        rate = float(self.profile.rate_hz if rate is None else rate)
        det0 = self.determinants if determinants is None else determinants
        target = float(self.cfg["zmp_margin"])
        notes = []
        tm = self.timing(speed=speed, step_length=step_length, cadence=cadence, t_ds=t_ds)
        probe = det0
        best = None
        for attempt in range(4):
            # joint speeds scale with cadence at a given step length: slow the stepping, keep the step
            _, _, worst_v = self.limits(self.walker.walk(tm, duration, min(rate, 50.0), probe, path))
            if worst_v[1] <= 0.97:
                if best is None:
                    best = self._search(tm, det0, duration, rate, path, balance)
                _, _, worst_v = self.limits(best[0])
                if worst_v[1] <= 1.0:
                    break
            f = tm.cadence_spm / (max(worst_v[1], 1.0) * 1.04)
            notes.append(f"cadence lowered from {tm.cadence_spm:.0f} to {f:.0f} steps/min for {worst_v[0]}'s "
                         f"max_velocity")
            tm = _scaled(tm, cadence=f)
            best = None
        if best is None:
            best = self._search(tm, det0, duration, rate, path, balance)
        if balance and t_ds is None and best[1]["min_margin"] < target:
            # longer double support gives the ZMP more time to cross between the feet
            cand = self._search(_scaled(tm, ds_scale=1.4), det0, duration, rate, path, balance)
            if cand[1]["min_margin"] > best[1]["min_margin"] and self.limits(cand[0])[2][1] <= 1.0:
                best = cand
                notes.append("double support lengthened x1.4 for balance")
        res, b = best
        ang, worst_p, worst_v = self.limits(res)
        if worst_p[1] < -1e-9:
            raise RetargetError(f"profile {self.profile.name!r}: this walk drives actuator {worst_p[0]} "
                                f"{-worst_p[1]:.3f} rad past its limit; ask for shorter steps or a lower speed")
        if worst_v[1] > 1.0:
            raise RetargetError(f"profile {self.profile.name!r}: this walk turns actuator {worst_v[0]} at "
                                f"{worst_v[1]:.2f} x its max_velocity; ask for a lower cadence")
        return RobotWalk(res, ang, b["min_margin"], worst_p, worst_v, b, notes, self.profile)

    def _search(self, tm, det0, duration, rate, path, balance):
        """The lateral pelvic displacement (the cart-table ZMP reference's reach over each stance foot) with the best
        worst-case ZMP margin: (walk, margin)."""
        if not balance:
            res = self.walker.walk(tm, duration, rate, det0, path)
            return res, self.margin(res)
        # search at a coarse rate (accelerations resolve fine at 50 Hz), then generate the winner at full rate
        coarse = min(rate, 50.0)
        scores = {}
        for share in (0.7, 0.85, 1.0, 1.15):  # how far over each stance foot the ZMP reference goes
            res = self.walker.walk(tm, duration, coarse, det0.with_(zmp_lateral=share), path)
            scores[share] = self.margin(res)["min_margin"]
        share = max(scores, key=scores.get)
        res = self.walker.walk(tm, duration, rate, det0.with_(zmp_lateral=share), path)
        return res, self.margin(res)
