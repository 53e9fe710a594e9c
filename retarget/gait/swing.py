"""Swing-foot trajectories of a robot walk: each sole stays flat, travels from its take-off pose to its landing
pose on a smooth trapezoid (velocity up on a raised cosine, level, down again: zero velocity and acceleration at
both ends, a low peak speed) and rises and falls the same way (peak ``lift`` m at mid-swing), so the servos see
no jump in speed at either end of a swing and no more speed in it than it needs."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .footsteps import FootPlan
from .phases import FLAT, LEFT, RIGHT, SWING, leg_phase


@dataclass
class FootTrack:
    """One sole over the walk, every array (F, ...): pose (x, z, psi), height of the sole above the ground (m),
    state (FLAT or SWING), progress through the swing (0..1, 0 in stance), and the path distance of the pose."""

    pose: np.ndarray
    height: np.ndarray
    state: np.ndarray
    u: np.ndarray
    distance: np.ndarray

    @property
    def grounded(self) -> np.ndarray:
        return self.state != SWING


#: share of a swing (and of each half of the lift) spent speeding up and slowing down
RAMP = 0.15
#: the same for the rise and the fall of the lift (each over half a swing)
LIFT_RAMP = 0.1


def smooth_trapezoid(u: np.ndarray, ramp: float = RAMP) -> np.ndarray:
    """0 -> 1 over u in [0, 1] with a velocity that rises on a raised cosine over ``ramp``, holds, and falls
    the same way: zero velocity and acceleration at both ends, and a peak velocity of only 1 / (1 - ramp) of the
    mean (a minimum-jerk blend peaks at 1.875 x): what limits a walk is the servos' speed."""
    u = np.clip(np.asarray(u, float), 0.0, 1.0)
    v = 1.0 / (1.0 - ramp)
    w = np.minimum(u, 1.0 - u)
    head = v * (0.5 * w - ramp / (2.0 * np.pi) * np.sin(np.pi * w / ramp))
    mid = v * (0.5 * ramp + (w - ramp))
    p = np.where(w < ramp, head, mid)
    return np.where(u <= 0.5, p, 1.0 - p)


def lift_profile(u: np.ndarray, ramp: float = RAMP) -> np.ndarray:
    """0 -> 1 -> 0 over a swing: up over the first half, down over the second, each a smooth trapezoid."""
    u = np.asarray(u, float)
    return smooth_trapezoid(2.0 * np.minimum(u, 1.0 - u), ramp)


def minimum_jerk(u: np.ndarray) -> np.ndarray:
    """0 -> 1 over u in [0, 1] on the minimum-jerk quintic 10u^3 - 15u^4 + 6u^5: zero velocity and acceleration at
    both ends and a peak acceleration of 5.77 x the mean speed per swing time (the smooth trapezoid's is 12.3 x),
    for a peak speed of 1.875 x the mean: a swing shaped for the servos' torque (their rotors' inertia) rather than
    for their top speed."""
    u = np.clip(np.asarray(u, float), 0.0, 1.0)
    return u * u * u * (10.0 + u * (-15.0 + 6.0 * u))


def lift_bump(u: np.ndarray) -> np.ndarray:
    """0 -> 1 -> 0 over a swing as 64 u^3 (1 - u)^3: zero velocity and acceleration at lift-off and touch-down and
    no velocity reversal at the top (the height turns over smoothly across the whole swing: a peak acceleration of
    24 x the lift per swing time squared, where two smooth trapezoids meeting at the top reverse in a tenth of it)."""
    u = np.clip(np.asarray(u, float), 0.0, 1.0)
    w = u * (1.0 - u)
    return 64.0 * w * w * w


def velocity_trapezoid(u: np.ndarray, travel, v0, v1, ramp: float = 0.25) -> np.ndarray:
    """Positions (F, J) at swing progress ``u`` (F,) in [0, 1] of joints that travel ``travel`` (J,) over the swing,
    starting at speed ``v0`` and ending at ``v1`` (J,, in travel per whole swing): the speed changes from ``v0`` to
    a level peak on a raised cosine over the first ``ramp`` of the swing and from it to ``v1`` over the last.
    Why this shape for a servo: its torque falls along the torque-speed line as it speeds up, so it should do its
    accelerating at low speed (the ramps) and then coast at the lowest peak speed that covers the travel; the stance
    leg's speed at take-off and landing is matched, so no jump in speed (a spike of torque) at either end."""
    u = np.clip(np.asarray(u, float), 0.0, 1.0)[:, None]
    travel, v0, v1 = (np.asarray(x, float)[None] for x in (travel, v0, v1))
    r = float(ramp)
    vp = (travel - 0.5 * r * (v0 + v1)) / (1.0 - r)

    def area(x):                      # integral of the raised cosine (1 - cos(pi x)) / 2 from 0 to x
        return 0.5 * x - np.sin(np.pi * x) / (2.0 * np.pi)

    head = v0 * u + (vp - v0) * r * area(np.minimum(u, r) / r)
    mid = 0.5 * r * (v0 + vp) + vp * (u - r)
    x = np.clip((u - (1.0 - r)) / r, 0.0, 1.0)
    tail = 0.5 * r * (v0 + vp) + vp * (1.0 - 2.0 * r) + vp * r * x + (v1 - vp) * r * area(x)
    return np.where(u < r, head, np.where(u <= 1.0 - r, mid, tail))


#: the swing's shapes by name: "torque" (minimum jerk, a smooth bump: the default), "speed" (smooth trapezoids)
SHAPES = {"torque": (minimum_jerk, lift_bump), "speed": (smooth_trapezoid, lift_profile)}


def foot_tracks(fp: FootPlan, t: np.ndarray, lift: float, ramp: float = RAMP, lift_ramp: float = LIFT_RAMP,
                shape: str = "torque") -> dict:
    """Both soles' tracks over times ``t`` (F,): {LEFT: FootTrack, RIGHT: FootTrack}; ``shape`` names the swing's
    travel and lift (:data:`SHAPES`; ``ramp`` and ``lift_ramp`` are the "speed" shape's)."""
    travel, rise = SHAPES[shape]
    if shape == "speed":
        travel = lambda u: smooth_trapezoid(u, ramp)          # noqa: E731
        rise = lambda u: lift_profile(u, lift_ramp)           # noqa: E731
    out = {}
    for leg in (LEFT, RIGHT):
        ph = leg_phase(fp.plan, leg, t)
        place = fp.place[leg]
        _, strike, start, end = fp.plan.of_leg(leg)
        sw = ph.state == SWING
        # strikes before t: the pose a stance foot rests at (at a strike itself the swing has u = 1: the landing)
        k = np.searchsorted(strike, t, side="left")
        rest = place[np.minimum(k, len(place) - 1)]
        a = place[np.minimum(ph.swing, len(place) - 1)]
        b = place[np.minimum(ph.swing + 1, len(place) - 1)]
        w = travel(ph.u)
        moving = a + w[:, None] * (b - a)
        pose = np.where(sw[:, None], moving, rest)
        height = np.where(sw, lift * rise(ph.u), 0.0)
        ds = np.concatenate([[0.0], end])
        d_rest = ds[np.minimum(k, len(ds) - 1)]
        d_move = start[np.minimum(ph.swing, len(start) - 1)] + w * (end[np.minimum(ph.swing, len(end) - 1)] -
                                                                    start[np.minimum(ph.swing, len(start) - 1)])
        out[leg] = FootTrack(pose, height, np.where(sw, SWING, FLAT), ph.u, np.where(sw, d_move, d_rest))
    return out
