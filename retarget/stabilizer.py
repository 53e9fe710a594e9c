"""A walk's balance stabiliser, closed loop on what the ankle servos report through the bus: the body over the foot.

A position-servo humanoid's sole rolls onto its outer edge in single support (the physics twin, the shipped
humanoid walking 0.11-0.14 m/s: the stance sole tilts 6-8 mrad and its centre of pressure sits on its outer edge, on
the person's 0.04 m soles and on the OP3-like 0.07 m ones alike; benchmarks/RESULTS.md session 6). The stance
hip's roll servo sags under the upper body, the pelvis
droops toward the swing side, the body falls inward faster than planned and the stance ankle's roll servo holds
it: the torque an ankle exerts on its foot is (centre of pressure - ankle) x the floor's force, so the ankle roll
torque IS the foot's lateral centre-of-pressure offset times the weight it carries. Yielding at the ankle (Kajita's
damping control on its own) lets the body fall further; holding the ankle stiffer rolls the sole further.

This stabiliser reads each ankle roll servo's torque every tick (Present_Current, or Present_Load, one sync read
of those servos and the knees only: :meth:`robot.actuator.ActuatorGroup.read_effort`) and turns the same leg's hip
roll to carry the body back over the foot, in proportion to the centre-of-pressure offset that torque means::

    c   = tau_ankle / (m g)                lateral CoP offset (m) were the foot carrying the whole weight
    c_f = low-pass(c, ``time`` s)          (the servo's current is noisy, the loop must not ring)
    hip roll goal += -``gain`` * c_f       (rad; |correction| <= ``limit``; never past the actuator's limits)

(a body shift by the stance hip, the "ZMP compensation by moving the body" of position-controlled humanoids). A
foot in the air carries no torque, so its leg's correction fades within ``time`` and the swing foot lands where
planned. Signs follow each actuator's axis (an axis written "-z" turns the other way).

In the same read it takes the knee servos' torque and gives each knee back ``knee`` of the sag its position loop
settles at under that torque (a servo of stiffness K holding tau settles tau / K short of its goal;
:func:`robot.physics_twin.position_stiffness` from the P gain the profile writes)::

    knee goal += ``knee`` * low-pass(tau_knee, 0.05 s) / K        (|correction| <= ``limit``)

Why: the stance leg's pitch servos sag under the body (knee and ankle together ~0.045 rad), the trunk leans back
by that much, and the swing foot, planned parallel to the pelvis, lands toe-up on one heel corner (the twin: every
touchdown at -45 mrad of pitch); once the soles no longer roll, those touchdowns set the least margin. With 0.3 of
the knee's sag given back they land at -39 mrad and the least margin rises 7.8 -> 10.3 mm at 0.1 m/s, 9.3 -> 14.7
mm at 0.13. A share, not all: from ~0.5 of it the soles roll onto their edges again (RESULTS.md session 6).

With ``level`` > 0 it also levels each sole in the air to the one on the ground, from the pose read back (the
drive's sink hands each tick's read to :meth:`Stabilizer.observe`; no extra bus traffic). A foot the plan has
more than LEVEL_LIFT above the other is in the air; the legs' FK (:class:`~.leg_chains.LegChains`, ~0.1 ms) gives
its sole's roll seen from the standing sole, from the angles read back and from the plan's, and an integrator
turns its ankle roll until the two agree (``level`` of the difference per LEVEL_TIME); once the plan puts it down
the correction fades over LEVEL_FADE::

    ankle roll goal += -(integral of level / LEVEL_TIME x (roll read back - roll planned) dt)   (|.| <= ``limit``)

Why: the stance hip's roll correction above, and its sag, tilt the pelvis, and the swing leg hangs from it: on the
fast walk (shaped swing, knee 1.1) the swing soles landed 1-2 deg rolled onto an edge, and the impact on one
corner is where the least margin was (RESULTS.md, session 7). Roll only: levelled in pitch too, to a standing sole
that is itself tipping onto its toe before it lifts, the landing foot came down toes first (1.5 deg).

The profile's ``[walk]`` table switches and tunes it (robot.profile checks the values, file:line): ``stabilizer =
false`` turns it off; ``stabilizer_gain`` (rad/m), ``stabilizer_time`` (s), ``stabilizer_limit`` (rad),
``stabilizer_knee`` (share, 0 leaves the knees alone), ``stabilizer_level`` (share, 0: no levelling). It runs
where the ankle roll servos report a torque; elsewhere it stays off with a note.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from robot.profile import Profile

from .errors import RetargetError
from .leg_chains import LegChains, roll

#: defaults: what the shipped humanoid is measured with (benchmarks/RESULTS.md, session 6)
GAIN = 1.0          # rad of hip roll per m of centre-of-pressure offset (0.015 rad for 15 mm); 1.5 rings at 0.1 m/s
TIME = 0.1          # s, the low-pass on the measured torque (0.03 s rings at 0.1 m/s with gain 1.5)
LIMIT = 0.1         # rad, the largest correction of a goal
KNEE = 0.3          # share of the knee's sag given back (0.2 .. 0.4 measured; 0.5 rolls a sole at 0.2 m/s asked)
KNEE_TIME = 0.05    # s, the low-pass on the knee torque
LEVEL = 0.2         # share of a swinging sole's measured roll the levelling removes per LEVEL_TIME (0: off); 0.15
                    # and 0.3 did worse on the fast walk (RESULTS.md session 7), the trapezoid walk is indifferent
LEVEL_TIME = 0.05   # s, the levelling's integrator time at share 1
LEVEL_LIFT = 0.002  # m, a foot planned this much above the other is in the air: its sole is levelled
LEVEL_FADE = 0.1    # s, over which a landed foot's levelling fades back to the plan
GRAVITY = 9.81
#: the profile's [walk] keys this module reads (the gait leaves them alone)
KEYS = ("stabilizer", "stabilizer_gain", "stabilizer_time", "stabilizer_limit", "stabilizer_knee",
        "stabilizer_level")
#: H-Anim joints: the leg's ankle and hip, by side; z is the roll axis (about forward)
LEGS = (("l_talocrural", "l_hip"), ("r_talocrural", "r_hip"))
KNEES = ("l_knee", "r_knee")


@dataclass(frozen=True)
class Settings:
    enabled: bool = True
    gain: float = GAIN
    time: float = TIME
    limit: float = LIMIT
    knee: float = KNEE
    level: float = LEVEL

    @classmethod
    def of(cls, profile: Profile) -> "Settings":
        """The profile's ``[walk]`` stabiliser keys over the defaults."""
        w = profile.walk
        s = cls(enabled=bool(w.get("stabilizer", True)), gain=float(w.get("stabilizer_gain", GAIN)),
                time=float(w.get("stabilizer_time", TIME)), limit=float(w.get("stabilizer_limit", LIMIT)),
                knee=float(w.get("stabilizer_knee", KNEE)), level=float(w.get("stabilizer_level", LEVEL)))
        s.check()
        return s

    def check(self) -> None:
        if not (math.isfinite(self.gain) and self.gain >= 0):
            raise RetargetError(f"stabilizer gain must be a number >= 0 rad/m, got {self.gain}")
        if not (math.isfinite(self.time) and self.time > 0):
            raise RetargetError(f"stabilizer time must be a positive number of seconds, got {self.time}")
        if not (math.isfinite(self.limit) and 0 <= self.limit <= 0.5):
            raise RetargetError(f"stabilizer limit must lie in 0..0.5 rad, got {self.limit}")
        if not (math.isfinite(self.knee) and 0 <= self.knee <= 1):
            raise RetargetError(f"stabilizer knee share must lie in 0..1, got {self.knee}")
        if not (math.isfinite(self.level) and 0 <= self.level <= 1):
            raise RetargetError(f"stabilizer level share must lie in 0..1, got {self.level}")


def _roll(profile: Profile, joint: str) -> tuple[int, float] | None:
    for k, a in enumerate(profile.actuators):
        if a.joint == joint and a.axis.lstrip("-") == "z":
            return k, (-1.0 if a.axis.startswith("-") else 1.0)
    return None


def roll_pairs(profile: Profile) -> list[tuple[int, int, float]]:
    """(ankle roll index, hip roll index, sign) per leg that has both; sign: how the hip turns per the ankle's sign
    of torque (the two actuators' axis senses)."""
    out = []
    for ankle, hip in LEGS:
        a, h = _roll(profile, ankle), _roll(profile, hip)
        if a is not None and h is not None:
            out.append((a[0], h[0], a[1] * h[1]))
    return out


def knees(profile: Profile) -> np.ndarray:
    """Profile indices of the knee actuators (H-Anim l_knee, r_knee)."""
    return np.array([k for k, a in enumerate(profile.actuators) if a.joint in KNEES], int)


class Stabilizer:
    """Per tick, ``__call__(t, goal) -> goal``: read the ankle roll and knee servos' torque from ``group`` (an
    :class:`~robot.actuator.ActuatorGroup` in ``profile``'s order; one read), return ``goal`` with each leg's hip
    roll and knee corrected, inside ``group``'s limits. ``reads``/``lost`` count the torque reads and those that came
    back incomplete (a lost read is taken as no torque: the corrections fade, they are not held)."""

    def __init__(self, group, profile: Profile, settings: Settings | None = None, rate_hz: float | None = None):
        from robot.physics_twin import position_stiffness

        self.settings = settings if settings is not None else Settings.of(profile)
        self.settings.check()
        pairs = roll_pairs(profile)
        if not pairs:
            raise RetargetError(f"{profile.name}: no leg with a roll actuator at both the ankle and the hip "
                                f"({', '.join(j for leg in LEGS for j in leg)}): nothing to stabilise")
        if not profile.mass > 0:
            raise RetargetError(f"{profile.name}: the stabiliser needs the body's mass ([body] mass)")
        self.group = group
        self.ankles = np.array([p[0] for p in pairs], int)
        self.hips = np.array([p[1] for p in pairs], int)
        self.sense = np.array([p[2] for p in pairs], float)
        stiff = position_stiffness(profile)
        # knees whose stiffness is known (a CAN drive's is not: its own loop holds it, nothing to give back)
        self.knees = knees(profile) if self.settings.knee > 0 else np.zeros(0, int)
        self.knees = self.knees[np.isfinite(stiff[self.knees])]
        self.knee_stiffness = stiff[self.knees]
        self.read = np.concatenate([self.ankles, self.knees])     # one sync read of these
        self.weight = float(profile.mass) * GRAVITY
        self.dt = 1.0 / float(rate_hz or profile.rate_hz)
        self.lower, self.upper = np.asarray(group.lower, float), np.asarray(group.upper, float)
        self.offset = np.zeros(len(pairs))          # m, the filtered centre-of-pressure offsets
        self.knee_torque = np.zeros(len(self.knees))  # N·m, filtered
        self.correction = np.zeros(len(pairs))      # rad, added to the hip roll goals on the last tick
        self.knee_correction = np.zeros(len(self.knees))
        self.reads = self.lost = 0
        self.peak = 0.0
        # the swing soles' levelling: each leg's ankle roll actuator (index, axis sense), the legs' FK
        self.chains = self.level_acts = self.level_sense = None
        self.present = None
        self.level_roll = np.zeros(2)                # rad about each foot's +Z (forward), left then right
        if self.settings.level > 0:
            self._level_setup(profile)

    def __call__(self, t: float, goal: np.ndarray) -> np.ndarray:
        s = self.settings
        try:
            tau = np.asarray(self.group.read_effort(self.read), float)
        except Exception:      # a lost reply: judging the bus is the supervisor's read's job; here, no torque
            tau = np.full(len(self.read), np.nan)
        self.reads += 1
        if not np.all(np.isfinite(tau)):
            self.lost += 1
            tau = np.where(np.isfinite(tau), tau, 0.0)
        n = len(self.ankles)
        self.offset += self.dt / (s.time + self.dt) * (tau[:n] / self.weight - self.offset)
        self.knee_torque += self.dt / (KNEE_TIME + self.dt) * (tau[n:] - self.knee_torque)
        self.correction = np.clip(-s.gain * self.sense * self.offset, -s.limit, s.limit)
        self.knee_correction = np.clip(s.knee * self.knee_torque / self.knee_stiffness, -s.limit, s.limit)
        self.peak = max(self.peak, float(np.abs(np.concatenate([self.correction, self.knee_correction])).max()))
        out = np.array(goal, float)
        fixes = [(self.hips, self.correction), (self.knees, self.knee_correction)]
        if self.chains is not None:
            fixes.append(self._level(goal))
        for idx, corr in fixes:
            if np.all(np.isfinite(out[idx])):      # a non-finite goal is the supervisor's to refuse
                out[idx] = np.clip(out[idx] + corr, self.lower[idx], self.upper[idx])
        return out

    def observe(self, present: np.ndarray) -> None:
        """The pose read back after a tick's goals (the drive's sink calls this): what the levelling measures."""
        p = np.asarray(present, float)
        if np.all(np.isfinite(p)):
            self.present = p

    def _level_setup(self, profile: Profile) -> None:
        rolls = [_roll(profile, ankle) for ankle, _ in LEGS]
        if any(r is None for r in rolls):
            return                       # a foot it cannot roll: no levelling
        try:
            self.chains = LegChains(profile)
        except ValueError:
            return
        self.level_acts = np.array([r[0] for r in rolls], int)
        self.level_sense = np.array([r[1] for r in rolls], float)

    def _level(self, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(ankle roll actuator indices, corrections): each sole planned in the air turned about its forward axis,
        by an integrator on its roll from the other sole read back against the roll the plan gives it, until it is
        as the plan has it; a sole planned on the ground lets its correction fade over LEVEL_FADE."""
        s = self.settings
        g = np.asarray(goal, float)
        if self.present is not None and np.all(np.isfinite(g)):
            planned, low = self.chains.feet(g)
            seen = None                  # the pose read back, only while a foot is planned in the air
            rate = s.level * self.dt / LEVEL_TIME
            for leg in (0, 1):
                other = 1 - leg
                if low[leg] - low[other] > LEVEL_LIFT:
                    if seen is None:
                        seen, _ = self.chains.feet(self.present)
                    err = roll(seen[leg], seen[other]) - roll(planned[leg], planned[other])
                    self.level_roll[leg] = float(np.clip(self.level_roll[leg] + rate * err, -s.limit, s.limit))
                else:
                    self.level_roll[leg] *= max(0.0, 1.0 - self.dt / LEVEL_FADE)
        # left side up (roll > 0) is undone about -Z
        corr = -self.level_sense * self.level_roll
        self.peak = max(self.peak, float(np.abs(self.level_roll).max()))
        return self.level_acts, corr

    def summary(self) -> dict:
        return {"stabilizer_reads": self.reads, "stabilizer_lost_reads": self.lost,
                "stabilizer_peak_correction_rad": round(self.peak, 4)}


def stabilizer_for(group, profile: Profile, rate_hz: float | None = None,
                   say=None) -> Stabilizer | None:
    """The profile's stabiliser on ``group``, or None where it is off, where the robot has no ankle and hip roll
    actuators or no mass, or where its ankle roll servos report no torque (one read to find out; a note to ``say``
    for the last two). Knees that report no torque are left alone (with a note)."""
    settings = Settings.of(profile)
    if not settings.enabled:
        return None
    if not roll_pairs(profile) or not profile.mass > 0:
        if say is not None:
            say("note: balance stabiliser off: it needs a roll actuator at each ankle and hip and the body's mass")
        return None
    stab = Stabilizer(group, profile, settings, rate_hz)
    try:
        probe = np.asarray(group.read_effort(stab.read), float)
    except Exception as e:
        probe, why = None, f"{type(e).__name__}: {e}"
    else:
        why = "they report none"
    n = len(stab.ankles)
    if probe is None or not np.all(np.isfinite(probe[:n])):
        if say is not None:
            say(f"note: balance stabiliser off: the ankle roll servos' torque cannot be read ({why})")
        return None
    if not np.all(np.isfinite(probe[n:])):
        if say is not None:
            say("note: balance stabiliser: the knee servos report no torque; their sag is left alone")
        stab = Stabilizer(group, profile, replace(settings, knee=0.0), rate_hz)
    return stab


__all__ = ["Settings", "Stabilizer", "knees", "roll_pairs", "stabilizer_for"]
