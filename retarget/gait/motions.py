"""The other motions of seed Fig 7.9 as high-level commands: running, jumping, squatting and forearm motion.

Each builds end-effector position curves (Cardinal / Kochanek-Bartels splines) and keyframed joint angles, and
takes hip, knee and ankle (or shoulder, elbow and wrist) angles from :class:`retarget.ik.Limb`, like the walk.
Results are :class:`rig.Clip` on H-Anim names. Lengths scale with the body; angles are radians.
"""
from __future__ import annotations

import math

import numpy as np

from rig import Clip, Skeleton, humanoid
from rig.rotation import axis_matrix, matrix_to_quat, quat_to_matrix

from ..errors import RetargetError
from ..ik import Limb
from ..splines import cardinal, kochanek_bartels
from .determinants import Determinants
from .params import run_timing
from .phases import LEFT
from .walk import LEGS, Walker, WalkResult

G = 9.81


def run(*, height: float = 1.75, skeleton: Skeleton | None = None, speed: float | None = None,
        cadence: float | None = None, duration: float = 6.0, rate: float = 100.0, duty: float = 0.36) -> WalkResult:
    """A run from standing to standing: the walk generator with a flight phase between steps (stance shorter
    than half a cycle), higher swings, deeper stance knee and stronger arm action."""
    sk = humanoid(1, height) if skeleton is None else skeleton
    tm = run_timing(sk.height, speed=speed, cadence=cadence, duty=duty)
    det = Determinants(apex_fraction=0.3, stance_knee_flexion=math.radians(40), arm_swing=math.radians(30),
                       elbow_flexion=math.radians(80), elbow_swing=math.radians(10),
                       toe_off_plantarflexion=math.radians(25), pelvic_rotation=math.radians(6),
                       lateral_fraction=0.01)
    return Walker(sk).walk(tm, duration, rate, det)


class _Body:
    """A standing body for the non-walking motions: feet planted at rest, legs and arms solved by IK."""

    def __init__(self, skeleton: Skeleton):
        self.w = Walker(skeleton)
        self.sk = skeleton
        self.arms = {side: Limb(skeleton, f"{side}_shoulder", f"{side}_elbow", f"{side}_radiocarpal")
                     for side in ("l", "r") if f"{side}_shoulder" in skeleton}

    def legs(self, rot, root, r_root, ankles, foot_rot):
        """Fill hip, knee and ankle rotations (F, J, 3, 3) for root positions (F, 3) / rotations (F, 3, 3) and ankle
        targets {leg: (F, 3)} with foot orientations {leg: (F, 3, 3)}."""
        base = _base(root, r_root, self.w.sacro_offset)
        for leg in LEGS:
            hip = root + np.einsum("fij,j->fi", r_root, self.w.hip_offset[leg])
            ref = 0.5 * (hip + ankles[leg]) + [0.0, 0.0, 0.5 * self.w.leg_length]  # knees forward, over the toes
            q, _ = self.w.limbs[leg].solve(ankles[leg], foot_rot[leg], base=base, reference=ref)
            m = quat_to_matrix(q)
            for k in range(3):
                rot[:, self.w.idx[LEGS[leg][k]]] = m[:, k]
        return base

    def clip(self, rot, root, rate, kind):
        return Clip(self.sk, matrix_to_quat(rot), root, rate, meta={"generator": f"retarget.gait.motions.{kind}"})


def _base(root, r_root, offset):
    base = np.zeros((len(root), 4, 4))
    base[:, :3, :3] = r_root
    base[:, :3, 3] = root + np.einsum("fij,j->fi", r_root, offset)
    base[:, 3, 3] = 1.0
    return base


def _frames(duration, rate):
    if not duration > 0 or not rate > 0:
        raise RetargetError(f"duration and rate must be positive, got {duration} s at {rate} Hz")
    n = int(round(duration * rate)) + 1
    return np.arange(n) / rate


def jump(*, height: float = 1.75, skeleton: Skeleton | None = None, jump_height: float | None = None,
         crouch: float = 0.2, rate: float = 100.0) -> Clip:
    """A standing vertical jump: crouch (``crouch`` of the leg length), push off, a ballistic flight that lifts
    the body ``jump_height`` m (default 0.12 of the body height), land, absorb, stand. Arms swing back in the
    crouch and up at take-off."""
    sk = humanoid(1, height) if skeleton is None else skeleton
    b = _Body(sk)
    w = b.w
    h = 0.12 * sk.height if jump_height is None else float(jump_height)
    if not 0 < h < sk.height:
        raise RetargetError(f"jump height must be between 0 and the body height, got {h} m")
    if not 0.05 <= crouch <= 0.45:
        raise RetargetError(f"crouch must be 0.05-0.45 of the leg length, got {crouch}")
    v0 = math.sqrt(2 * G * h)
    t_flight = 2 * v0 / G
    L = w.leg_length
    y_stand = w.root[1] - (w.rest_reach(LEFT) - w.reach(LEFT, math.radians(4)))
    y_low = y_stand - crouch * L
    y_to = y_stand - 0.02 * L  # legs almost straight at take-off and touch-down
    # timeline: stand, crouch, push (rise to take-off), flight, land (absorb), rise back to standing
    t_c, t_p = 0.5, 0.6
    t0 = 0.4
    times = [0.0, t0, t0 + t_c, t0 + t_c + t_p]
    to = times[-1]
    td = to + t_flight
    times += [td, td + 0.35, td + 1.0, td + 1.4]
    vals = [y_stand, y_stand, y_low, y_to, y_to, y_low + 0.3 * (y_stand - y_low), y_stand, y_stand]
    t = _frames(times[-1], rate)
    y = kochanek_bartels(np.array(times), np.array(vals), t, tension=[1, 1, 1, 0, 0, 0, 1, 1])
    air = (t > to) & (t < td)
    ta = t - to
    y = np.where(air, y_to + v0 * ta - 0.5 * G * ta ** 2, y)  # ballistic between take-off and touch-down
    rise = np.where(air, y - y_to, 0.0)
    root = np.tile(w.root, (len(t), 1))
    root[:, 1] = y
    # the hips sit back over the feet as the knees bend, so the body's weight stays over the feet
    sink = np.clip((y_stand - y) / max(y_stand - y_low, 1e-9), 0.0, 1.0)
    root[:, 2] -= 0.6 * crouch * L * sink
    lean = math.radians(30) * sink
    r_root = axis_matrix(0, lean)
    ankles, feet = {}, {}
    tuck = np.sin(np.pi * np.clip(ta / t_flight, 0, 1)) * 0.1 * L * air
    for leg in LEGS:
        a = np.tile(w.feet[leg].ankle, (len(t), 1))
        a[:, 1] += rise + tuck
        ankles[leg] = a
        feet[leg] = np.broadcast_to(np.eye(3), (len(t), 3, 3))
    rot = np.broadcast_to(np.eye(3), (len(t), len(sk), 3, 3)).copy()
    rot[:, 0] = r_root
    b.legs(rot, root, r_root, ankles, feet)
    if w.idx["vl5"] is not None:
        rot[:, w.idx["vl5"]] = axis_matrix(0, -0.5 * lean)
    arm_t = np.array([0.0, t0, t0 + t_c, to, td, td + 0.35, times[-1]])
    arm_v = np.radians([0, 0, 50, -150, -60, 20, 0])  # back in the crouch, overhead at take-off
    sh = kochanek_bartels(arm_t, arm_v, t, end_tangent="zero")
    for side in ("l", "r"):
        if w.idx[f"{side}_shoulder"] is not None:
            rot[:, w.idx[f"{side}_shoulder"]] = axis_matrix(0, sh)
            rot[:, w.idx[f"{side}_elbow"]] = axis_matrix(0, np.full(len(t), -math.radians(15)))
    return b.clip(rot, root, rate, "jump")


def squat(*, height: float = 1.75, skeleton: Skeleton | None = None, depth: float = 0.25, reps: int = 2,
          period: float = 2.5, rate: float = 100.0) -> Clip:
    """Squats: the pelvis sinks ``depth`` of the leg length and rises, ``reps`` times, ``period`` s each, feet
    flat; the hips sit back and the trunk leans forward while the arms reach forward to keep the weight over the
    feet."""
    sk = humanoid(1, height) if skeleton is None else skeleton
    if not 0.05 <= depth <= 0.5:
        raise RetargetError(f"squat depth must be 0.05-0.5 of the leg length, got {depth}")
    if reps < 1 or not period > 0.5:
        raise RetargetError("squats need reps >= 1 and a period over 0.5 s")
    b = _Body(sk)
    w = b.w
    L = w.leg_length
    y_stand = w.root[1] - (w.rest_reach(LEFT) - w.reach(LEFT, math.radians(4)))
    keys_t, keys_v = [0.0], [0.0]
    for k in range(reps):
        start = 0.5 + k * period
        keys_t += [start, start + 0.5 * period]
        keys_v += [0.0, 1.0]
    keys_t += [0.5 + reps * period, 1.0 + reps * period]
    keys_v += [0.0, 0.0]
    t = _frames(keys_t[-1], rate)
    sink = kochanek_bartels(np.array(keys_t), np.array(keys_v), t, tension=1.0, end_tangent="zero")
    sink = np.clip(sink, 0.0, 1.0)
    root = np.tile(w.root, (len(t), 1))
    root[:, 1] = y_stand - depth * L * sink
    root[:, 2] -= 0.6 * depth * L * sink
    lean = math.radians(40) * depth / 0.35 * sink
    r_root = axis_matrix(0, lean)
    ankles = {leg: np.tile(w.feet[leg].ankle, (len(t), 1)) for leg in LEGS}
    feet = {leg: np.broadcast_to(np.eye(3), (len(t), 3, 3)) for leg in LEGS}
    rot = np.broadcast_to(np.eye(3), (len(t), len(sk), 3, 3)).copy()
    rot[:, 0] = r_root
    b.legs(rot, root, r_root, ankles, feet)
    if w.idx["vl5"] is not None:
        rot[:, w.idx["vl5"]] = axis_matrix(0, -0.3 * lean)
    for side in ("l", "r"):
        if w.idx[f"{side}_shoulder"] is not None:
            rot[:, w.idx[f"{side}_shoulder"]] = axis_matrix(0, -math.radians(80) * sink - 0.7 * lean)
    return b.clip(rot, root, rate, "squat")


def forearm(*, height: float = 1.75, skeleton: Skeleton | None = None, side: str = "r", reps: int = 3,
            period: float = 1.6, tension: float = 0.0, rate: float = 100.0) -> Clip:
    """Forearm motion: the wrist follows a Cardinal spline (``tension``) from the hanging rest up in front of the
    shoulder and back, ``reps`` times; shoulder and elbow angles come from the arm's IK (elbow swivel down)."""
    sk = humanoid(1, height) if skeleton is None else skeleton
    if side not in ("l", "r", "both"):
        raise RetargetError(f"side must be l, r or both, got {side!r}")
    if reps < 1 or not period > 0.3:
        raise RetargetError("forearm motion needs reps >= 1 and a period over 0.3 s")
    b = _Body(sk)
    w = b.w
    t = _frames(reps * period + 0.6, rate)
    rot = np.broadcast_to(np.eye(3), (len(t), len(sk), 3, 3)).copy()
    root = np.tile(w.root, (len(t), 1))
    from rig.fk import forward_kinematics
    world = forward_kinematics(sk, matrix_to_quat(rot[:1]), root[:1])[0]
    for s in (("l", "r") if side == "both" else (side,)):
        limb = b.arms.get(s)
        if limb is None:
            raise RetargetError(f"skeleton {sk.name!r} has no {s} arm")
        sh = sk.centers[sk.index(f"{s}_shoulder")]
        el = sk.centers[sk.index(f"{s}_elbow")]
        wr = sk.centers[sk.index(f"{s}_radiocarpal")]
        upper, fore = np.linalg.norm(el - sh), np.linalg.norm(wr - el)
        # control points: hanging, forearm forward (elbow at 90 deg), curled up near the shoulder, and back
        p = np.array([wr, el + [0.0, 0.0, fore], el + [0.0, 0.75 * fore, 0.45 * fore], el + [0.0, 0.0, fore], wr])
        p = p - sh
        u = np.clip((t - 0.3) / period, 0.0, reps) % 1.0 * 4.0
        u = np.where(t >= 0.3 + reps * period, 4.0, u)
        u = np.where(t < 0.3, 0.0, u)
        target = sh + cardinal(p, u, tension)
        parent = sk.parents[sk.index(f"{s}_shoulder")]
        base = np.broadcast_to(world[parent], (len(t), 4, 4))
        ref = np.tile(el + [0.0, -0.1 * upper, -0.3 * upper], (len(t), 1))  # elbow stays down and back
        q, _ = limb.solve(target, base=base, reference=ref)
        m = quat_to_matrix(q)
        for k, j in enumerate((f"{s}_shoulder", f"{s}_elbow", f"{s}_radiocarpal")):
            rot[:, sk.index(j)] = m[:, k]
    return b.clip(rot, root, rate, "forearm")
