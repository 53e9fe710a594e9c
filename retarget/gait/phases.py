"""Footstep plan and per-frame leg phases (seed 7.4.2, Fig 7.6): stance, swing and double support.

A walk from standing is a list of swings. Swing ``i`` lifts a foot at ``lift[i]`` and puts it down at
``strike[i] = lift[i] + t_swing``; consecutive strikes are ``t_step`` apart, so each foot lifts ``t_ds`` after the
other one lands (one double support per step, eq. 7.20). Feet are placed at path distances (m): both start side by
side at 0; the step lengths ramp up over the first steps and down over the last, and the last swing brings the
foot beside the other one, so the walk starts and ends standing.
Within stance a foot rolls over the heel after the strike (heel rocker), lies flat, then rolls over the ball of the
foot (heel off) before it lifts.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import RetargetError
from .params import GaitTiming

LEFT, RIGHT = 0, 1
#: per-frame state codes of a leg
FLAT, HEEL_ROCKER, HEEL_OFF, SWING = 0, 1, 2, 3
#: step lengths of the first and last steps, as fractions of the steady step length
RAMP = (0.5, 0.8)


@dataclass
class StepPlan:
    """The swings of a walk, in time order; every array is (S,).

    leg     LEFT (0) or RIGHT (1)
    lift, strike   times, s
    start, end     path distances (m) the foot leaves from and lands at
    t_end   time the walk ends (standing again), s
    """

    timing: GaitTiming
    leg: np.ndarray
    lift: np.ndarray
    strike: np.ndarray
    start: np.ndarray
    end: np.ndarray
    t_end: float
    t_rocker: float
    t_heel_off: float

    @property
    def steps(self) -> int:
        return len(self.leg)

    @property
    def distance(self) -> float:
        """Path distance covered, m."""
        return float(self.end[-1])

    def of_leg(self, leg: int):
        """(lift, strike, start, end) of one leg's swings, each (S_leg,)."""
        m = self.leg == leg
        return self.lift[m], self.strike[m], self.start[m], self.end[m]


def plan_steps(timing: GaitTiming, duration: float, first: int = RIGHT, t_start: float | None = None,
               t_settle: float | None = None, ramp=RAMP) -> StepPlan:
    """The swings that fit a walk of ``duration`` seconds from standing to standing.

    t_start   standing double support before the first lift (default one step time), s
    t_settle  time after the last strike for the body to come to rest (default one step time), s
    """
    t_start = timing.t_step_s if t_start is None else float(t_start)
    t_settle = timing.t_step_s if t_settle is None else float(t_settle)
    room = duration - t_start - t_settle - timing.t_swing_s
    n = int(np.floor(room / timing.t_step_s + 1e-9)) + 1 if room >= 0 else 0
    if n < 2:
        need = t_start + t_settle + timing.t_swing_s + timing.t_step_s
        raise RetargetError(f"a walk of {duration:.2f} s is too short for two steps at this cadence "
                            f"(it needs at least {need:.2f} s)")
    i = np.arange(n)
    strike = t_start + timing.t_swing_s + i * timing.t_step_s
    lift = strike - timing.t_swing_s
    leg = (first + i) % 2
    # step lengths: each strike lands this far ahead of the previous strike (the first, of the standing feet)
    e = np.ones(n)
    k = min(len(ramp), (n - 1) // 2)
    e[:k] = ramp[:k]
    e[n - 1 - k:n - 1] = np.minimum(e[n - 1 - k:n - 1], ramp[:k][::-1])
    e[-1] = 0.0  # the last foot comes alongside the other one
    land = np.cumsum(e) * timing.step_length_m
    start = np.concatenate([[0.0, 0.0], land[:-2]])
    if timing.t_ds_s > 0:
        rocker, heel_off = 0.6 * timing.t_ds_s, timing.t_ds_s + 0.25 * timing.t_swing_s
    else:  # running: a short stance between flights
        rocker, heel_off = 0.15 * timing.t_stance_s, 0.4 * timing.t_stance_s
    return StepPlan(timing, leg, lift, strike, start, land, float(strike[-1] + t_settle), rocker, heel_off)


@dataclass
class LegPhase:
    """Per-frame phase of one leg; every array is (F,).

    state   FLAT, HEEL_ROCKER, HEEL_OFF or SWING
    swing   index (into this leg's swings) of the swing in progress, or of the next one
    u       progress 0..1 through the current swing (0 outside swings)
    anchor  path distance (m) of the foot on the ground in stance, or of the take-off in swing
    """

    state: np.ndarray
    swing: np.ndarray
    u: np.ndarray
    anchor: np.ndarray


def leg_phase(plan: StepPlan, leg: int, t) -> LegPhase:
    """Where one leg is at times ``t`` (F,) seconds."""
    t = np.asarray(t, float)
    lift, strike, start, end = plan.of_leg(leg)
    k = np.searchsorted(strike, t, side="left")  # next strike at or after t
    kk = np.minimum(k, len(strike) - 1)
    in_swing = (k < len(strike)) & (t >= lift[kk])
    u = np.where(in_swing, (t - lift[kk]) / (strike[kk] - lift[kk]), 0.0)
    prev_strike = np.where(k > 0, strike[np.maximum(k - 1, 0)], -np.inf)
    anchor = np.where(k > 0, end[np.maximum(k - 1, 0)], start[0])
    anchor = np.where(in_swing, start[kk], anchor)
    state = np.full(t.shape, FLAT)
    heel_off = (~in_swing) & (k < len(strike)) & (t >= lift[kk] - plan.t_heel_off)
    rocker = (~in_swing) & (t < prev_strike + plan.t_rocker)
    state[heel_off] = HEEL_OFF
    state[rocker] = HEEL_ROCKER
    state[in_swing] = SWING
    return LegPhase(state, kk, u, anchor)


def support_intervals(plan: StepPlan) -> dict:
    """Double-support (both feet down) and flight (both up) intervals (start, end) (n, 2), s."""
    nxt = np.concatenate([plan.lift[1:], [plan.t_end]])
    both_down = np.concatenate([[[0.0, plan.lift[0]]], np.stack([plan.strike, nxt], 1)])
    ds = both_down[both_down[:, 1] > both_down[:, 0]]
    flight = np.stack([nxt[:-1], plan.strike[:-1]], 1)
    return {"double": ds, "flight": flight[flight[:, 1] > flight[:, 0]]}
