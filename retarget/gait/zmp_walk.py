"""The zmp generator as RobotGait calls it: a walk request (speed, step length or cadence; a path or a turn in
place) -> a :class:`~.robot_result.RobotWalk`, slowed until every servo keeps under its ``max_velocity`` (with a
note), refused before anything is sent where it cannot be, or where it would leave a position limit or its soles.
The body (:class:`~.robot_walk.ZmpWalker`) is built once per body and setting and kept for the process."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from robot.profile import Profile

from ..errors import RetargetError
from .params import MAX_CADENCE, rescaled as _scaled
from .path import Path
from .phases import LEFT, RIGHT
from .robot_walk import ZmpPlan, ZmpWalker
from .servo_sag import sag_compensation
from .servo_torque import servo_torque


_WALKERS: dict = {}
#: steps of the shorter walk the search for a cadence judges where the swing is shaped (zmp_robot_walk)
PROBE_STEPS = 12
#: the default of ``[walk] shaped_swing`` (:func:`shaped_swing`): the servo-angle swing shaped for
#: the servos' torque-speed line (joint_swing.servo_swing) instead of session 5's trapezoid. Off: on the shipped
#: humanoid's OP3-like soles it plans 0.2 m/s asked at 0.18 m/s (trapezoid: 0.144) but its legs' reaction puts the
#: centre of pressure on a sole's edge for ~3.6 % of that walk (trapezoid: 0.4 %) and costs 10-40 s of planning
#: (benchmarks/RESULTS.md, session 6 (gait6))
SHAPED_SWING = False


def shaped_swing(cfg: dict) -> bool:
    """Whether a walk of these ``[walk]`` settings shapes its swings (the profile's ``shaped_swing``, else
    :data:`SHAPED_SWING`)."""
    v = cfg.get("shaped_swing")
    return SHAPED_SWING if v is None else bool(v)


def plan_options(gait, *, path: Path | None = None, turn: float = 0.0) -> dict:
    """The keyword arguments :meth:`ZmpWalker.plan` gets for a walk of ``gait`` (a RobotGait) from its profile's
    ``[walk]`` settings: what :func:`zmp_robot_walk` plans with, for anyone who plans the same walk again."""
    cfg = gait.cfg
    stand = float(cfg["stand_time"])
    return dict(path=path, turn=turn, foot_lift=cfg["foot_lift"], step_width=gait.zmp.step_width,
                preview=float(cfg["preview"]), max_turn=float(cfg["max_turn"]), t_start=stand, t_settle=stand,
                zmp_margin=float(cfg["zmp_margin"]), torque_share=float(cfg["torque_share"]),
                shaped_swing=shaped_swing(cfg),
                # a turn in place keeps the swing of session 4 (smooth trapezoids through the IK): the torque-shaped
                # swing lets the torque check step it faster (~180 instead of ~150 steps/min), and in the physics
                # twin the shipped humanoid then ends a 0.5 rad turn tilted 0.6-0.8 rad (RESULTS.md, session 5)
                joint_swing=not turn, swing_shape="speed" if turn else "torque")


def zmp_walker(profile: Profile, knee: float, foot_width: float, foot_length: float,
               step_width: float | None = None) -> ZmpWalker:
    """A ZmpWalker for this body and these settings, built once per process (the IK limbs and the standing pose
    are most of a cold walk's cost); keyed on what the walker reads, not on the profile object."""
    sk = profile.skeleton
    key = (sk.name, sk.offsets.tobytes(), tuple(s.name + str(s.offset) for s in sk.sites),
           tuple((a.name, a.joint, a.axis, a.lower, a.upper) for a in profile.actuators), knee, foot_width,
           foot_length, step_width)
    w = _WALKERS.get(key)
    if w is None:
        if len(_WALKERS) >= 8:
            _WALKERS.pop(next(iter(_WALKERS)))
        w = _WALKERS[key] = ZmpWalker(profile, stance_knee_flexion=knee, foot_width=foot_width,
                                      foot_length=foot_length, step_width=step_width)
    return w


def zmp_robot_walk(gait, *, speed=None, step_length=None, cadence=None, t_ds=None, duration: float = 10.0,
                   rate=None, path: Path | None = None, turn: float | None = None, _probe: bool = True):
    """RobotGait.walk with the zmp generator: see :mod:`.robot` for the arguments and what is checked."""
    from .determinants import Determinants
    from .robot_result import RobotWalk
    from .walk import WalkResult

    profile = gait.profile
    cfg = gait.cfg
    rate = float(profile.rate_hz if rate is None else rate)
    if not rate > 0:
        raise RetargetError(f"frame rate must be positive, got {rate}")
    if not duration > 0:
        raise RetargetError(f"walk duration must be positive, got {duration} s")
    turn = float(turn or 0.0)
    if turn and (speed is not None or step_length is not None):
        raise RetargetError("give a turn in place or a speed / step length, not both (walk an arc with a path)")
    if not math.isfinite(turn):
        raise RetargetError(f"turn must be a finite angle in radians, got {turn}")
    capped = None
    try:
        tm = gait.timing(speed=speed, step_length=step_length, cadence=cadence, t_ds=t_ds)
    except RetargetError as e:
        if "tops out" not in str(e):
            raise
        # faster than the step relation goes: start from its top cadence, which the servos then slow further
        capped = 0.98 * MAX_CADENCE / math.sqrt(gait.ratio)
        tm = gait.timing(cadence=capped, t_ds=t_ds)
    share = float(cfg["double_support"])

    def with_ds(tm):
        ds = tm.t_ds_s if t_ds is not None else share * tm.t_step_s
        tm = replace(tm, t_ds_s=ds, t_stance_s=tm.t_step_s + ds, t_swing_s=tm.t_step_s - ds)
        return replace(tm, step_length_m=0.0, speed_mps=0.0) if turn else tm

    tm = with_ds(tm)
    walker = gait.zmp
    stand = float(cfg["stand_time"])
    kw = plan_options(gait, path=path, turn=turn)
    vmax = np.array([a.max_velocity for a in profile.actuators])
    names = [a.name for a in profile.actuators]
    notes = []
    asked, binding = tm, None
    share_tau = float(cfg["torque_share"])
    last_torque = []            # [actuator, peak N·m, ratio] when torque (not speed) was the binding limit
    def at(f):
        if step_length is not None or turn:   # keep the asked step (or the spot), step more slowly
            return with_ds(_scaled(asked, cadence=f))
        return with_ds(gait.timing(cadence=f, t_ds=t_ds))   # down the step relation: shorter and slower

    def probe(tm):
        if not (kw["joint_swing"] and kw["shaped_swing"]) or not _probe:
            return duration
        return min(duration, 2.0 * stand + tm.t_swing_s + PROBE_STEPS * tm.t_step_s)

    def attempt(tm, full=False):
        # the search judges a shorter walk (its start, PROBE_STEPS steps, its stop: every kind of swing the long
        # one has) and the walk it settles on is planned and judged whole below: the shaped swing's programmes
        # (one per swing and pass) make a long walk's plan cost ~1 s
        span = duration if full else probe(tm)
        try:
            zp = walker.plan(tm, span, rate, **kw)
        except RetargetError as e:
            if binding is None or "too short" not in str(e):
                raise
            what = "torque" if torque_bound else "max_velocity"
            raise RetargetError(f"profile {profile.name!r}: this walk is too fast for {binding}'s {what}, and "
                                f"slowed enough for it ({tm.cadence_spm:.0f} steps/min) it no longer fits in "
                                f"{duration:.1f} s; ask for a lower speed or a longer walk") from None
        peak = np.abs(np.diff(zp.angles, axis=0)).max(axis=0) * rate
        k = int(np.argmax(peak / vmax))
        # the torque the plan asks against what each servo gives at that speed (a share of it: see servo_torque)
        need, have, held = servo_torque(profile, zp, rate)
        still = held.max(axis=0) / share_tau
        kh = int(np.argmax(still))
        if still[kh] > 1.0:         # the body's weight alone: no slower walk carries it
            raise RetargetError(f"profile {profile.name!r}: this walk needs {still[kh] * share_tau:.2f} of actuator "
                                f"{names[kh]}'s stall torque just to carry the body (over walk.torque_share "
                                f"{share_tau:g}) at any cadence; ask for stronger servos, a lighter body or "
                                f"straighter knees (walk.stance_knee_flexion)")
        tau = (need / np.maximum(have, 1e-9)).max(axis=0) / share_tau
        kt = int(np.argmax(tau))
        if tau[kt] > peak[k] / vmax[k]:
            last_torque[:] = [names[kt], float(need[:, kt].max()), float(tau[kt])]
            return zp, float(tau[kt]), names[kt]
        return zp, float(peak[k] / vmax[k]), names[k]

    zp, ratio, worst = attempt(tm)
    too_fast = None
    torque_bound = False
    for _ in range(8):
        if ratio <= 1.0:
            break
        if binding is None:
            binding, torque_bound = worst, bool(last_torque) and last_torque[0] == worst
        too_fast = tm.cadence_spm
        # joint speeds grow about as the cadence squared along the step relation (step ~ f, speed ~ f^2)
        # (at most 0.6x a try: a servo asked near its no-load speed has almost no torque left, a ratio without bound)
        tm = at(tm.cadence_spm * max(0.6, 1.0 / math.sqrt(ratio * 1.03)))
        zp, ratio, worst = attempt(tm)
    else:
        if last_torque and last_torque[0] == worst:
            raise RetargetError(f"profile {profile.name!r}: this walk needs {last_torque[1]:.2f} N·m of actuator "
                                f"{worst}, {ratio:.2f} x the walk.torque_share {share_tau:g} of what its servo "
                                f"gives, even at {tm.cadence_spm:.0f} steps/min; ask for a lower speed, or "
                                f"stronger servos")
        raise RetargetError(f"profile {profile.name!r}: this walk turns actuator {worst} at {ratio:.2f} x its "
                            f"max_velocity even at {tm.cadence_spm:.0f} steps/min; ask for a lower speed or "
                            f"cadence")
    if too_fast is not None:
        # that estimate overshoots: split the difference to the last cadence that was too fast, a few times
        lo, hi = tm.cadence_spm, too_fast
        for _ in range(3):
            if ratio > 0.97:
                break
            cand = at(math.sqrt(lo * hi))
            z2, r2, w2 = attempt(cand)
            if r2 <= 1.0:
                tm, zp, ratio, worst, lo = cand, z2, r2, w2, cand.cadence_spm
            else:
                hi = cand.cadence_spm
    stretched = None
    if speed is not None and not turn and tm is not asked:
        # Slowed along the step relation, the walk takes shorter steps as it slows. Its servos' torque binds in the
        # swing, whose joint accelerations grow with the cadence at a given speed (travel ~ step ~ v / f over a
        # swing time ~ 1 / f: acceleration ~ v f): longer steps at a lower cadence keep more of the speed asked.
        # Bisect on the speed between what the relation gave and what was asked, each at a few lower cadences.
        # (the top of the interval is capped so that any request well over what the servos carry ends in the same
        # walk: otherwise a faster request would bisect to different, and at times slower, midpoints)
        lo_v = tm.speed_mps
        hi_v = min(asked.speed_mps, 2.5 * lo_v)
        for k in range(6):
            # the speed asked itself first (in longer steps it may need no slowing at all), then the bisection
            v = hi_v if k == 0 else 0.5 * (lo_v + hi_v)
            found = None
            for share_f in (0.72, 0.85, 0.6):
                base = gait.timing(speed=v, t_ds=t_ds)
                f = base.cadence_spm * share_f
                cand = with_ds(replace(gait.timing(cadence=f, t_ds=t_ds), step_length_m=v * 60.0 / f, speed_mps=v))
                try:
                    z2, r2, w2 = attempt(cand)
                except RetargetError:
                    continue
                if r2 <= 1.0 and z2.ik_ok.all() and float(z2.planned_margin.min()) >= 0.0:
                    found = (cand, z2, r2, w2)
                    break
            if found is None:
                hi_v = v
            else:
                (tm, zp, ratio, worst), lo_v = found, v
                stretched = tm
                if k == 0:
                    break
    if probe(tm) < duration:
        # the whole walk, judged as the short one was; where its steps ask more than the short one's, the search
        # again on whole walks
        full = attempt(tm, full=True)
        if full[1] > 1.0:
            return zmp_robot_walk(gait, speed=speed, step_length=step_length, cadence=cadence, t_ds=t_ds,
                                  duration=duration, rate=rate, path=path, turn=turn, _probe=False)
        zp, ratio, worst = full
    if capped is not None:
        asked_for = (f"{speed:.2f} m/s" if speed is not None else f"{cadence:.0f} steps/min" if cadence is not None
                     else f"a {step_length:.3f} m step")
        notes.insert(0, f"{asked_for} needs more than the step relation's {MAX_CADENCE / math.sqrt(gait.ratio):.0f} "
                        f"steps/min: started from {capped:.0f}")
    if tm is not asked:
        what = "torque" if torque_bound else "max_velocity"
        kept = abs(tm.speed_mps - asked.speed_mps) < 1e-9
        d = 3 if f"{asked.speed_mps:.3f}" != f"{tm.speed_mps:.3f}" else 4     # a slowing that 3 digits hide
        speed_note = ("the speed kept" if kept else
                      f"speed {asked.speed_mps:.{d}f} -> {tm.speed_mps:.{d}f} m/s")
        notes.append(f"cadence lowered from {asked.cadence_spm:.0f} to {tm.cadence_spm:.0f} steps/min ({speed_note}) "
                     f"for {binding}'s {what}"
                     + (f", in longer steps ({tm.step_length_m * 100:.1f} cm) than the step relation's"
                        if stretched is not None else ""))
    # the goals sent: the planned pose plus the sag each stance hip's roll servo will give under its load (the
    # clip stays the planned pose); every check below is on what is sent
    zp.angles = zp.angles + sag_compensation(profile, zp)
    bad = ~zp.ik_ok.all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise RetargetError(f"profile {profile.name!r}: at {zp.t[i]:.2f} s the legs cannot put the soles where this "
                            f"walk needs them inside the servo limits; ask for shorter steps or a lower speed")
    lo, hi = profile.limits
    inside = np.minimum(zp.angles - lo, hi - zp.angles).min(axis=0)
    kp = int(np.argmin(inside))
    if inside[kp] < -1e-9:
        raise RetargetError(f"profile {profile.name!r}: this walk drives actuator {names[kp]} {-inside[kp]:.3f} rad "
                            f"past its limit; ask for shorter steps or a lower speed")
    target = float(cfg["zmp_margin"])
    planned = float(zp.planned_margin.min())
    body = float(zp.margin.min())
    if planned < 0.0:
        raise RetargetError(f"profile {profile.name!r}: the planned ZMP leaves the soles by {-planned * 1e3:.1f} mm; "
                            f"ask for a lower cadence or a longer double support")
    if min(planned, body) < target:
        notes.append(f"worst ZMP margin {min(planned, body) * 1e3:.1f} mm is under walk.zmp_margin "
                     f"{target * 1e3:.1f} mm")
    peak = np.abs(np.diff(zp.angles, axis=0)).max(axis=0) * rate if len(zp.angles) > 1 else np.zeros(len(names))
    kv = int(np.argmax(peak / vmax))
    curves = _curves(zp, walker)
    result = WalkResult(zp.clip, tm, zp.footsteps.plan, Determinants().with_(flat_foot=True), zp.footsteps.path,
                        curves, zp.ik_ok)
    balance = {"com": zp.com, "zmp": zp.zmp, "margin": zp.margin, "min_margin": body, "com_margin": zp.com_margin,
               "min_com_margin": float(zp.com_margin.min()), "planned_zmp": zp.zmp_plan,
               "planned_margin": zp.planned_margin, "min_planned_margin": planned, "zmp_reference": zp.zmp_ref,
               "com_plan": zp.com_plan,
               # (actuator, share used) of the limit that binds: peak speed / max_velocity, or the torque the plan
               # asks / (walk.torque_share x what the servo gives at that speed), whichever is higher
               "servo_load": (worst, ratio)}
    return RobotWalk(result, zp.angles, min(planned, body), (names[kp], float(inside[kp])),
                     (names[kv], float(peak[kv] / vmax[kv])), balance, notes, profile)


def _curves(zp: ZmpPlan, walker: ZmpWalker) -> dict:
    """The named curves a WalkResult carries (plots, summaries)."""
    c = {"t": zp.t, "pelvis": zp.pelvis, "pelvic_rotation": zp.yaw, "pelvic_tilt": np.zeros_like(zp.yaw),
         "lateral": np.zeros_like(zp.yaw), "zmp_reference": zp.zmp_ref, "zmp_plan": zp.zmp_plan,
         "com_plan": zp.com_plan}
    c["pelvis_distance"] = 0.5 * (zp.tracks[LEFT].distance + zp.tracks[RIGHT].distance)
    for leg, side in ((LEFT, "l"), (RIGHT, "r")):
        tr = zp.tracks[leg]
        ankle, _ = walker.ankle_targets(leg, tr.pose, tr.height)
        c.update({f"{side}_ankle_distance": tr.distance, f"{side}_ankle_height": ankle[:, 1],
                  f"{side}_pitch": np.zeros_like(tr.height), f"{side}_state": tr.state, f"{side}_ankle": ankle})
    return c
