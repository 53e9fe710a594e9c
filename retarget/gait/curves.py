"""Low-level curves of a walk (seed 7.4.1): ankle velocity and distance curves, the swing position curves, the
foot pitch curve and the keyframed pelvis curves.

The double interpolant: each swing's ankle path is a Cardinal spline (eq. 7.14) through lift-off, apex,
pre-strike and strike points in the (path distance, height) plane; a velocity curve made of straight lines
(zero in stance, a trapezoid in swing, Fig 7.7) integrates to a distance curve with ease-in and ease-out
(Fig 7.8), and the arc-length table of the position spline turns each distance back into a point on it, so the
foot is where its distance curve says.
"""
from __future__ import annotations

import numpy as np

from ..splines import ArcLength, cardinal_coefficients, kochanek_bartels
from .phases import HEEL_ROCKER, SWING, LegPhase, StepPlan


def swing_distance(u, ramp: float = 0.35) -> np.ndarray:
    """Distance fraction 0..1 covered at swing progress ``u`` (0..1) under a trapezoidal velocity curve whose
    ramps each take ``ramp`` of the swing (ramp 0.5 is a triangle). Integral of :func:`swing_speed`."""
    r = float(np.clip(ramp, 1e-6, 0.5))
    u = np.clip(np.asarray(u, float), 0.0, 1.0)
    k = 1.0 / (1.0 - r)  # peak of the unit-area trapezoid
    up = 0.5 * k * u * u / r
    mid = k * (u - 0.5 * r)
    down = 1.0 - 0.5 * k * (1.0 - u) ** 2 / r
    return np.where(u < r, up, np.where(u > 1.0 - r, down, mid))


def swing_speed(u, ramp: float = 0.35) -> np.ndarray:
    """d(distance fraction)/du of :func:`swing_distance`: straight lines from 0 up to 1/(1-ramp) and back to 0."""
    r = float(np.clip(ramp, 1e-6, 0.5))
    u = np.clip(np.asarray(u, float), 0.0, 1.0)
    k = 1.0 / (1.0 - r)
    return k * np.minimum(1.0, np.minimum(u, 1.0 - u) / r)


class FootGeometry:
    """Rest geometry of one foot in the walker's frame (x left, y up, z forward, from the root's ground point).

    ankle, ball (metatarsophalangeal joint), heel and toe (sites), (3,) each, metres; ground height.
    """

    def __init__(self, ankle, ball, heel, toe, ground: float):
        self.ankle, self.ball, self.heel, self.toe = (np.asarray(p, float) for p in (ankle, ball, heel, toe))
        self.ground = float(ground)

    @property
    def length(self) -> float:
        return float(self.toe[2] - self.heel[2])

    def rolled_ball(self, toe_pitch) -> np.ndarray:
        """Ball (metatarsophalangeal joint) positions (N, 3) when the toes pitch ``toe_pitch`` (N,) rad about the
        toe tip (positive lifts the ball: the push-off onto the toes before lift-off)."""
        c, s = np.cos(toe_pitch), np.sin(toe_pitch)
        d = self.ball - self.toe
        return np.stack([np.full_like(c, self.ball[0]), self.toe[1] + c * d[1] - s * d[2],
                         self.toe[2] + s * d[1] + c * d[2]], -1)

    def ankle_about(self, pivot: np.ndarray, pitch) -> np.ndarray:
        """Ankle (N, 3) when the foot is pitched by ``pitch`` (N,) rad (positive lifts the heel) about a point of
        it that stays where it is at rest (the heel or the ball)."""
        c, s = np.cos(pitch), np.sin(pitch)
        d = self.ankle - pivot
        y = pivot[1] + c * d[1] - s * d[2]
        z = pivot[2] + s * d[1] + c * d[2]
        return np.stack([np.full_like(y, self.ankle[0]), y, z], -1)


class SwingCurves:
    """The Cardinal position curves of one leg's swings, with their arc-length tables."""

    def __init__(self, foot: FootGeometry, start, end, pitch_lift, pitch_strike, apex_height: float,
                 apex_at: float = 0.3, pre_strike_at: float = 0.85, pre_strike_height: float | None = None,
                 tension: float = 0.0, toe_lift=0.0):
        start, end = np.asarray(start, float), np.asarray(end, float)
        pitch_lift = np.asarray(pitch_lift, float)
        ball = foot.rolled_ball(np.broadcast_to(np.asarray(toe_lift, float), pitch_lift.shape))
        lift = _ankle_about_each(foot, np.broadcast_to(foot.ball, ball.shape), pitch_lift, ball)  # (S, 3)
        strike = foot.ankle_about(foot.heel, -np.asarray(pitch_strike, float))
        z0 = start + lift[:, 2] - foot.ankle[2]  # the ankle's path distance at lift-off and at strike
        z3 = end + strike[:, 2] - foot.ankle[2]
        span = z3 - z0
        ph = 0.25 * apex_height if pre_strike_height is None else pre_strike_height
        pts = np.stack([
            np.stack([z0, lift[:, 1]], -1),
            np.stack([z0 + apex_at * span, np.full_like(z0, foot.ankle[1] + apex_height)], -1),
            np.stack([z0 + pre_strike_at * span, strike[:, 1] + ph], -1),
            np.stack([z3, strike[:, 1]], -1),
        ], axis=1)  # (S, 4, 2): (distance, height)
        # a foot that does not travel (a standing swing) still lifts: keep the points distinct
        self.points = pts
        self.tension = tension
        # the curves are evaluated many times (the table, then every swing frame): keep their section polynomials
        self.coef = cardinal_coefficients(pts, tension)  # (S, 3, 4, 2)
        self.table = ArcLength(self._shared, 0.0, 3.0, samples=48, batch=len(pts))
        self._flat_s = (self.table.s + self._offsets()[:, None]).ravel()
        self._flat_u = np.broadcast_to(self.table.u, self.table.s.shape).ravel()

    def _shared(self, u):
        """Every swing at the same parameters (rows of ``u`` (S, N) are equal): (S, N, 2)."""
        seg, f = self._split(u[0])
        return np.einsum("sniD,ni->snD", self.coef[:, seg], np.stack([f ** 3, f * f, f, np.ones_like(f)], -1))

    @staticmethod
    def _split(u):
        seg = np.minimum(np.floor(u).astype(np.int64), 2)
        return seg, u - seg

    def _offsets(self):
        return np.arange(len(self.points)) * (float(self.table.s[:, -1].max()) + 1.0)

    def at(self, swing, fraction) -> np.ndarray:
        """Points (N, 2) = (path distance, height) of swings ``swing`` (N,) at distance fractions (N,) 0..1."""
        length = self.table.s[swing, -1]
        d = np.clip(fraction, 0.0, 1.0) * length + self._offsets()[swing]
        seg, f = self._split(np.interp(d, self._flat_s, self._flat_u))
        c = self.coef[swing, seg]  # (N, 4, 2)
        return ((c[:, 0] * f[:, None] + c[:, 1]) * f[:, None] + c[:, 2]) * f[:, None] + c[:, 3]


def foot_pitch(plan: StepPlan, leg: int, t, lift_pitch, strike_pitch, swing_neutral_at: float = 0.5):
    """Foot pitch (F,) rad of one leg (positive heel up): zero while flat, rising about the ball in heel-off to
    ``lift_pitch`` (S_leg,) at lift-off, back through zero in swing to ``-strike_pitch`` at the strike, and down
    about the heel to flat over the heel rocker. Kochanek-Bartels keys; tension 1 where the foot lies flat."""
    lift, strike, _, _ = plan.of_leg(leg)
    n = len(lift)
    tsw = strike - lift
    kt = np.stack([lift - plan.t_heel_off, lift, lift + swing_neutral_at * tsw, strike, strike + plan.t_rocker], 1)
    kv = np.stack([np.zeros(n), lift_pitch, np.zeros(n), -np.broadcast_to(strike_pitch, (n,)), np.zeros(n)], 1)
    ten = np.tile([1.0, 0.0, 0.0, 0.0, 1.0], n)
    times = np.concatenate([[min(t[0], kt[0, 0]) - 1.0], kt.ravel(), [max(t[-1], kt[-1, -1]) + 1.0]])
    vals = np.concatenate([[0.0], kv.ravel(), [0.0]])
    return kochanek_bartels(times, vals, t, np.concatenate([[1.0], ten, [1.0]]))


def toe_pitch(plan: StepPlan, leg: int, t, toe_lift, share: float = 0.5, relax: float = 0.3):
    """Toe pitch (F,) rad of one leg: zero until the last ``share`` of heel-off, rising smoothly to ``toe_lift``
    (S_leg,) at lift-off (the foot rolls onto the toe tips), back to zero over the first ``relax`` of the swing."""
    lift, strike, _, _ = plan.of_leg(leg)
    t = np.asarray(t, float)
    q = np.broadcast_to(np.asarray(toe_lift, float), lift.shape)
    nxt = np.searchsorted(lift, t, side="left")  # the next lift-off at or after t, and the one before
    kn, kp = np.minimum(nxt, len(lift) - 1), np.maximum(nxt - 1, 0)
    rise = np.clip(1.0 + (t - lift[kn]) / max(share * plan.t_heel_off, 1e-9), 0.0, 1.0) * (nxt < len(lift))
    fall = np.clip(1.0 - (t - lift[kp]) / (relax * (strike[kp] - lift[kp])), 0.0, 1.0) * (nxt > 0)
    smooth = lambda s: s * s * (3.0 - 2.0 * s)  # noqa: E731
    return np.maximum(q[kn] * smooth(rise), q[kp] * smooth(fall))


def ankle_track(plan: StepPlan, leg: int, phase: LegPhase, foot: FootGeometry, pitch, swings: SwingCurves,
                ramp: float, toes=None):
    """Per frame (F,): the ankle's path distance, its height, and the foot's anchor distance for the ground frame.

    In stance the ankle follows the foot rolling over its heel or ball; in swing, the distance curve traverses
    the position spline by arc length.
    """
    f = len(phase.state)
    dist = np.empty(f)
    height = np.empty(f)
    st = phase.state
    stance = st != SWING
    rocker = (st == HEEL_ROCKER)[:, None]
    pivot = np.where(rocker, foot.heel, foot.ball)[stance]
    moved = None if toes is None else np.where(rocker, foot.heel, foot.rolled_ball(toes))[stance]
    a = _ankle_about_each(foot, pivot, pitch[stance], moved)
    dist[stance] = phase.anchor[stance] + a[:, 2] - foot.ankle[2]
    height[stance] = a[:, 1]
    sw = st == SWING
    if sw.any():
        p = swings.at(phase.swing[sw], swing_distance(phase.u[sw], ramp))
        dist[sw], height[sw] = p[:, 0], p[:, 1]
    return dist, height


def _ankle_about_each(foot: FootGeometry, pivot, pitch, moved=None):
    """Ankles (N, 3) of a foot pitched ``pitch`` (N,) about ``pivot`` (N, 3) (a point of it at rest), which has
    moved to ``moved`` (N, 3) (the ball rolled up onto the toes; default: it stays)."""
    c, s = np.cos(pitch), np.sin(pitch)
    d = foot.ankle - pivot
    base = pivot if moved is None else moved
    y = base[:, 1] + c * d[:, 1] - s * d[:, 2]
    z = base[:, 2] + s * d[:, 1] + c * d[:, 2]
    return np.stack([np.full_like(y, foot.ankle[0]), y, z], -1)


def ankle_speed_curve(plan: StepPlan, leg: int, t, ramp: float = 0.35):
    """The ankle velocity curve of Fig 7.7 (F,) m/s along the path, and its distance curve of Fig 7.8 (F,) m:
    zero in stance, straight-line ramps in swing."""
    lift, strike, start, end = plan.of_leg(leg)
    k = np.clip(np.searchsorted(lift, t, side="right") - 1, 0, len(lift) - 1)
    u = np.clip((t - lift[k]) / (strike[k] - lift[k]), 0.0, 1.0)
    travel = end[k] - start[k]
    before = t < lift[0]
    dist = np.where(before, start[0], start[k] + travel * swing_distance(u, ramp))
    speed = np.where(before | (u <= 0) | (u >= 1), 0.0, travel * swing_speed(u, ramp) / (strike[k] - lift[k]))
    return speed, dist
