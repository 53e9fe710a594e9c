"""The pipelines the command line runs: a source of motion -> a robot's actuators, through the realtime loop.

Sources give (A,) actuator angles of the driven robot for a loop time: a puppet's encoders retargeted
(:class:`PuppetSource`), precomputed angles such as a generated walk (:class:`AnglesSource`), or one source over
another for some actuators (:class:`Overlay`). :func:`drive` runs one onto an
:class:`~robot.actuator.ActuatorGroup` under a :class:`~robot.supervisor.Supervisor`: start gate, ramp-in from the
present pose to the source's first one, every goal inside the limits (clamped, and counted), stale input held then
stopped, faults handled by the profile's policy, the safe state confirmed at the end; the present pose is read back
each tick. :func:`puppet_to_robot` and :func:`walk_with_puppet_arm` are the two jobs built from these.
"""
from __future__ import annotations

from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable

import numpy as np

from rig.clip import Clip, Pose
from robot.actuation import actuator_clip, actuator_to_joint_rotations, joint_to_actuator_angles
from robot.actuator import ActuatorGroup
from robot.hardware import Hardware
from robot.profile import CAN_PROTOCOLS, Profile
from robot.safety import SafetyPolicy
from robot.sim_hand import SimHand
from robot.supervisor import Supervisor
from robot.twin import simulated_twin

from .bvh_recorder import BvhRecorder
from .errors import RetargetError
from .loop import ActuatorSource, ActuatorStage, Frame, Loop, LoopStats, RetargetStage, SimulatedClock, Source
from .retarget import Retargeter

Say = Callable[[str], None]


# --- sources -----------------------------------------------------------------------------------------------------
class PuppetSource:
    """A puppet's encoders (torque off) as the driven robot's actuator angles: read, pose, retarget, map.

    ``hand(t)``, when given, moves a simulated puppet before each read (a simulated person, :class:`SimHand`)."""

    def __init__(self, read: Callable[[], np.ndarray], puppet: Profile, robot: Profile,
                 hand: Callable[[float], None] | None = None):
        self.hand = hand
        self.read = ActuatorSource(read, puppet)
        self.stages = [RetargetStage(Retargeter(puppet.skeleton, robot.skeleton)), ActuatorStage(robot)]

    def __call__(self, t: float) -> Frame:
        if self.hand is not None:
            self.hand(t)
        frame = self.read(t)
        for stage in self.stages:
            frame = stage(frame)
        return frame


@dataclass
class AnglesSource:
    """Precomputed (F, A) actuator angles at ``rate`` Hz (a generated walk); holds the last frame at the end."""

    angles: np.ndarray
    rate: float

    def __call__(self, t: float) -> Frame:
        k = min(max(int(round(t * self.rate)), 0), len(self.angles) - 1)
        return Frame(t, None, self.angles[k])


@dataclass
class Overlay:
    """``top``'s angles for the actuators in ``mask``, ``base``'s for the rest."""

    base: Source
    top: Source
    mask: np.ndarray

    def __call__(self, t: float) -> Frame:
        b, o = self.base(t), self.top(t)
        return Frame(t, o.pose, np.where(self.mask, o.angles, b.angles))


# --- running -----------------------------------------------------------------------------------------------------
@dataclass
class DriveRun:
    """What a drive did: the loop's statistics, the goals asked and sent, the pose read back each tick, and what
    the supervisor decided."""

    stats: LoopStats
    asked: np.ndarray           # (T, A) rad, what the source asked
    sent: np.ndarray            # (T, A) rad, what went out (inside the limits)
    times: np.ndarray           # (T,) s, loop time of each read-back
    present: np.ndarray         # (T, A) rad, read back after each tick's goal (NaN where the reply was lost)
    clamped_fraction: float     # share of ticks with any goal clamped
    supervisor: dict = field(default_factory=dict)

    def tracking_error(self) -> np.ndarray:
        """|reading - the goal sent one tick before|, (T-1, A) rad (lost readings left out)."""
        e = np.abs(self.present[1:] - self.sent[:-1])
        return e[np.all(np.isfinite(e), axis=1)]

    def even(self, rate: float) -> np.ndarray:
        """The read-back pose on an even time grid at ``rate`` (a late tick drops a sample), (F, A) rad."""
        ok = np.all(np.isfinite(self.present), axis=1)
        t, p = self.times[ok], self.present[ok]
        grid = np.arange(0.0, t[-1] + 1e-9, 1.0 / rate)
        return np.stack([np.interp(grid, t, p[:, k]) for k in range(p.shape[1])], axis=1)


class SupervisedSink:
    """The loop's sink onto the actuators: each frame's goal through the supervisor, and the pose read back."""

    def __init__(self, supervisor: Supervisor, on_tick: Callable | None = None,
                 stabilize: Callable[[float, np.ndarray], np.ndarray] | None = None):
        self.supervisor, self.on_tick, self.stabilize = supervisor, on_tick, stabilize
        self.asked, self.sent, self.present, self.times = [], [], [], []

    def __call__(self, frame: Frame) -> None:
        # the stabiliser's corrections are part of what is asked: the supervisor still checks every goal
        asked = frame.angles if self.stabilize is None or frame.stale else self.stabilize(frame.t, frame.angles)
        sent = self.supervisor.step(asked, fresh=not frame.stale)
        self.asked.append(np.asarray(asked, float))
        self.sent.append(sent)
        self.times.append(frame.t)
        present = self.supervisor.read_present()
        self.present.append(present)
        observe = getattr(self.stabilize, "observe", None)
        if observe is not None:         # a stabiliser that closes its loop on the pose read back
            observe(present)
        if self.on_tick is not None:
            self.on_tick(frame, sent, present)

    @property
    def clamped_fraction(self) -> float:
        if not self.sent:
            return 0.0
        return float(np.mean(np.any(np.abs(np.array(self.sent) - np.array(self.asked)) > 1e-9, axis=1)))


class StatusSink:
    """Calls ``show(status)`` about ``hz`` times a second with what a person watching a run wants: loop time, rate,
    late ticks, tracking error, the hottest actuator, the supervisor's fault counts."""

    def __init__(self, supervised: SupervisedSink, show: Callable[[dict], None], rate_hz: float, hz: float = 5.0):
        self.supervised, self.show, self.every = supervised, show, max(1, int(rate_hz / hz))
        self.n = 0

    def __call__(self, frame: Frame) -> None:
        self.n += 1
        if self.n % self.every:
            return
        s = self.supervised
        err = np.abs(s.present[-1] - s.sent[-2]) if len(s.sent) > 1 else np.zeros(1)
        sup = s.supervisor
        self.show({"t": frame.t, "ticks": len(s.sent), "tracking_error_rad": float(np.nanmax(err)),
                   "temperature_c": sup.temperature, "faults": {k: v for k, v in sup.counts.items()
                                                                if k not in ("start", "ramped in")}})


def drive(robot: ActuatorGroup, source: Source, *, rate_hz: float, duration: float, sinks: Iterable = (),
          progress: Callable[[float], None] | None = None, policy: SafetyPolicy = SafetyPolicy(),
          say: Say | None = None, status: Callable[[dict], None] | None = None,
          read: Callable[[], np.ndarray] | None = None, on_tick: Callable | None = None,
          clock: Callable[[], float] | None = None, sleep: Callable[[float], None] | None = None,
          stabilize: Callable[[float, np.ndarray], np.ndarray] | None = None) -> DriveRun:
    """Run ``source`` onto ``robot`` for ``duration`` s at ``rate_hz`` under a supervisor (see the module's text);
    the safe state is confirmed however the run ends. ``status(dict)`` gets a live status a few times a second;
    ``read`` replaces the robot's own read for the pose read back, and ``on_tick(frame, sent, present)`` sees each
    tick's goal as sent and the pose read back (a recorder's hooks). ``clock``/``sleep`` run the whole drive on
    another clock (a :class:`~retarget.loop.SimulatedClock` for simulations and tests; the robot's groups and the
    simulated servos must then share it). ``stabilize(t, goal) -> goal`` corrects each fresh goal before the
    supervisor checks it (:class:`~retarget.stabilizer.Stabilizer`)."""
    timing = {k: v for k, v in (("clock", clock), ("sleep", sleep)) if v is not None}
    sup = Supervisor(robot, policy, say=say, read=read, **timing)
    try:
        sup.start(source(0.0).angles, rate_hz)
        sink = SupervisedSink(sup, on_tick, stabilize)
        extra = [StatusSink(sink, status, rate_hz)] if status is not None else []
        stats = Loop(source, [], [sink, *sinks, *extra], rate_hz=rate_hz, **timing).run(duration, progress=progress)
    finally:
        sup.stop()
    return DriveRun(stats, np.array(sink.asked), np.array(sink.sent), np.array(sink.times), np.array(sink.present),
                    sink.clamped_fraction, sup.summary())


def summary_of(run: DriveRun) -> dict:
    """The run's summary as ``drive --json`` prints it."""
    track = run.tracking_error()
    sup = run.supervisor
    return {"rate_hz": round(run.stats.rate_hz, 3), "late_ticks": run.stats.overruns, "ticks": run.stats.ticks,
            "clamped_fraction": round(run.clamped_fraction, 4),
            "tracking_error_rad_p50": round(float(np.median(track)), 5) if track.size else None,
            "tracking_error_rad_p99": round(float(np.percentile(track, 99)), 5) if track.size else None,
            "faults": {k: v for k, v in sup["counts"].items() if k not in ("start", "ramped in", "safe state")},
            "safe_state_ok": sup["safe_state_ok"], "unconfirmed": sup["unconfirmed"]}


def _notes(say: Say | None, *groups: ActuatorGroup) -> None:
    if say is not None:
        for g in groups:
            for note in g.notes:
                say(f"note: {note}")


# --- the jobs: one path for puppet, demo and drive ----------------------------------------------------------------
def clip_angles(clip: Clip, robot: Profile, rate: float) -> np.ndarray:
    """A motion clip (any skeleton H-Anim names map onto) as the robot's actuator angles at ``rate``, (F, A) rad."""
    c = clip.resample(rate) if abs(clip.rate - rate) > 1e-9 else clip
    moved = Retargeter(c.skeleton, robot.skeleton)(c)
    return joint_to_actuator_angles(robot, moved.rotations)


def replay_angles(path, robot: Profile, rate: float, target: str = "robot") -> np.ndarray:
    """The goals a recording sent to ``target``, as ``robot``'s actuator angles on an even grid at ``rate``,
    (F, A) rad; every actuator of the profile must be in the recording."""
    from .record import read_recording

    track = read_recording(path).goals(target)
    names = [a.name for a in robot.actuators]
    missing = [n for n in names if n not in track.names]
    if missing:
        raise RetargetError(f"{path}: the recording has no goals for {', '.join(missing)} of {robot.name!r} "
                            f"(it has: {', '.join(track.names)})")
    values = track.even(rate)
    return values[:, [track.names.index(n) for n in names]]


@dataclass
class Job:
    """What one run did: the drive, the profiles it ran on (a twin's with ``sim``), the scan rows."""

    run: DriveRun
    robot: Profile
    found: list = field(default_factory=list)
    physics: dict | None = None     # a walk's stabiliser counts; the physics twin's verdict (fell, CoP margin, ...)

    def summary(self) -> dict:
        return dict(summary_of(self.run), robot=self.robot.name, **(self.physics or {}))


def check_lockstep(*profiles: Profile | None) -> None:
    """Refuse (:class:`RetargetError`) a lockstep run the twins of ``profiles`` cannot keep: a CAN bus's simulated
    motors answer on the wall clock."""
    for who in profiles:
        for bname, spec in (who.buses.items() if who is not None else ()):
            if spec.protocol in CAN_PROTOCOLS and any(a.bus == bname for a in who.actuators):
                raise RetargetError(f"{who.name}: bus {bname!r} is a CAN bus ({spec.protocol}), whose simulated "
                                    "motors answer on the wall clock: lockstep runs serial-bus twins only")


def run_job(robot: Profile, *, angles: np.ndarray | None = None, puppet: Profile | None = None,
            duration: float | None = None, rate_hz: float | None = None, sim: bool = False, progress=None,
            say: Say | None = None, status=None, record=None, sinks: Iterable = (),
            announce: Callable[[list, Profile], None] | None = None, physics: bool = False,
            lockstep: bool = False, walk: bool = False) -> Job:
    """Drive ``robot`` (its simulated twin with ``sim``) from precomputed ``angles`` (F, A) at ``rate_hz`` (a walk,
    a clip, a replay), from a ``puppet`` (live, torque off), or from both (the puppet's joints from the puppet, the
    rest from the angles), supervised. ``record`` (a path) records it to MCAP: per source and per bus the raw ticks
    as read, joint angles, goals as sent, the body's frames, supervisor events. ``announce(found, target)`` is
    called once every actuator has answered. ``physics`` (with ``sim``) puts MuJoCo under the twin's servos, paced
    to the wall clock (:mod:`robot.physics_twin`), and the job's summary says whether the robot fell, how far and
    fast it went, and its least centre-of-pressure margin. ``lockstep`` (with ``sim``) runs the whole job on
    simulated time (:class:`~retarget.loop.SimulatedClock`: the servos, the physics and the loop share it), as fast
    as the computer allows with every tick on schedule: what a loaded machine or a test wants, and not a timing
    check. ``walk``: the angles are a robot walk, balanced by the profile's stabiliser
    (:mod:`retarget.stabilizer`: on unless ``[walk] stabilizer = false``, where the ankle servos report a torque)."""
    if angles is None and puppet is None:
        raise ValueError("run_job needs angles, a puppet, or both")
    for wanted, what in ((physics, "the physics twin runs under simulated servos: physics"),
                         (lockstep, "simulated time is the simulated servos' clock: lockstep")):
        if wanted and not sim:
            raise RetargetError(f"{what} needs sim")
    if lockstep:
        check_lockstep(robot, puppet)
    hz = float(rate_hz or robot.rate_hz)
    clock = SimulatedClock() if lockstep else None
    on_clock = {"clock": clock} if lockstep else {}
    timing = {"clock": clock, "sleep": clock.sleep} if lockstep else {}
    twin_of = (lambda p: simulated_twin(p, clock=clock)) if lockstep else simulated_twin
    target = twin_of(robot) if sim else robot
    plant = balance = None
    if physics:
        import time

        from robot.physics_twin import physics_twin

        plant, balance = physics_twin(robot, target, clock=clock or time.perf_counter, paced=not lockstep,
                                      start=None if angles is None else np.asarray(angles, float)[0])
    names = [a.name for a in robot.actuators]
    with ExitStack() as stack:
        rec = None
        if record is not None:
            from .record import McapRecorder

            meta = {"robot": robot.name, "sim": str(sim)}
            rec = stack.enter_context(McapRecorder(record, metadata=meta, **on_clock))
            rec.profile("robot", robot)
        body = stack.enter_context(Hardware(target, rate_hz=hz, **on_clock))
        groups, found = [body], []
        source = AnglesSource(np.asarray(angles, float), hz) if angles is not None else None
        if puppet is not None:
            rig = twin_of(puppet) if sim else puppet
            arm = stack.enter_context(Hardware(rig, **on_clock))
            groups.append(arm)
            found += arm.check()
            arm.disable()   # a puppet is moved by hand: a simulated one by a simulated hand
            read = arm.read if rec is None else rec.reader("puppet", arm, puppet)
            if rec is not None:
                rec.profile("puppet", puppet)
            live = PuppetSource(read, puppet, robot, SimHand(rig))
            if source is None:
                source = live
            else:
                arm_joints = {a.joint for a in puppet.actuators}
                source = Overlay(source, live, np.array([a.joint in arm_joints for a in robot.actuators]))
        _notes(say, *groups)
        if announce is not None:
            announce(found + body.check(), target)
        length = duration if duration is not None else (len(angles) / hz if angles is not None else 10.0)
        hooks = {"say": say}
        if rec is not None:
            source = rec.clocked(source)

            def on_tick(frame, sent, present):
                rec.goals("robot", names, sent, t_loop=frame.t)
                if np.all(np.isfinite(present)):
                    q = actuator_to_joint_rotations(robot, present[None])[0]
                    rec.pose("robot", Pose(robot.skeleton, q, robot.skeleton.centers[0].copy()), t_loop=frame.t)

            def both(message):
                rec.say(message)
                if say is not None:
                    say(message)

            hooks = dict(read=rec.reader("robot", body, target), on_tick=on_tick, say=both)
        stab = None
        if walk:
            from .stabilizer import stabilizer_for

            stab = stabilizer_for(body, robot, hz, say=say)
        run = drive(body, source, rate_hz=hz, duration=length, policy=robot.safety, progress=progress,
                    status=status, sinks=sinks, stabilize=stab, **hooks, **timing)
    verdict = None if not walk else {"stabilizer": stab is not None, **(stab.summary() if stab else {})}
    if plant is not None:
        plant.detach()
        rtf = plant.real_time_factor
        verdict = dict(verdict or {}, **balance.summary(),
                       physics_real_time_factor=None if rtf is None else round(rtf, 2),
                       physics_lag_s=round(plant.lag, 3))
        if plant.lag > 0 and say is not None:
            say(f"note: the physics fell {plant.lag:.2f} s behind the wall clock (the CPU could not keep up)")
    return Job(run, target, found, verdict)


def puppet_to_robot(puppet: Profile, robot: Profile, *, duration: float, rate_hz: float | None = None,
                    record: Path | None = None, progress=None, say: Say | None = None) -> dict:
    """`marionette puppet`: capture a puppet arm (torque off) and drive the robot with it; ``record`` writes the
    retargeted motion as BVH as the run goes (a kill loses at most the last 100 ms). Returns the run summary."""
    hz = float(rate_hz or robot.rate_hz)
    with ExitStack() as stack:
        sinks = [stack.enter_context(BvhRecorder(record, robot.skeleton, hz))] if record is not None else []
        job = run_job(robot, puppet=puppet, duration=duration, rate_hz=hz, progress=progress, say=say, sinks=sinks)
    run = job.run
    final = run.present[np.all(np.isfinite(run.present), axis=1)][-1]
    return {"puppet": puppet.name, "robot": robot.name, **run.stats.as_dict(),
            "clamped_fraction": round(run.clamped_fraction, 4),
            "tracking_error_rad": round(float(np.abs(final - run.sent[-1]).max()), 4),
            "driven_actuators": int(np.sum(np.ptp(run.asked, axis=0) > 1e-6)) if len(run.asked) else 0,
            "recorded": str(record) if record else None, "safe_state": robot.safe_state,
            "safe_state_ok": run.supervisor["safe_state_ok"], "supervisor": run.supervisor["counts"]}


@dataclass
class PuppetWalk:
    """The demo's run: the robot walks a generated gait while a puppet arm drives its arm."""

    run: DriveRun
    servo_clip: Clip             # what the servos did, read back, carried by the gait's pelvis path
    found: list = field(default_factory=list)


def walk_with_puppet_arm(robot: Profile, puppet: Profile, walk_angles: np.ndarray, walk_clip: Clip, *,
                         duration: float, sim: bool = False, record=None, progress=None,
                         say: Say | None = None) -> PuppetWalk:
    """Legs (and everything the puppet does not reach) from a walk, the puppet's joints from the puppet."""
    def announce(found, target):
        if say is not None:
            ports = ", ".join(f"{s.port or s.options.get('interface')} ({s.protocol})"
                              for p in (target, puppet) for s in p.buses.values())
            say(f"3/5 buses: {len(found)} servos answered on {ports}")
            say(f"4/5 driving: legs from the gait, arm from the puppet, {robot.rate_hz:g} Hz for {duration:g} s "
                "(after a ramp-in from the present pose)")

    job = run_job(robot, angles=walk_angles, puppet=puppet, duration=duration, sim=sim, record=record,
                  progress=progress, announce=announce, walk=True)
    run = job.run
    grid = np.arange(0.0, run.times[-1] + 1e-9, 1.0 / robot.rate_hz)
    clip = actuator_clip(robot, run.even(robot.rate_hz), robot.rate_hz, walk_clip.sample(grid).root_position)
    return PuppetWalk(run, clip, job.found)
