"""The physics twin: MuJoCo under a profile's simulated servos, the byte-exact bus on top.

:class:`MujocoPlant` steps a MuJoCo model once per servo control period (1 ms): each servo's firmware
(:class:`drivers.sim.firmware.Firmware`: its motion profile, position PID from its control table, the motor's
torque-speed line) gives the torque on its hinge, MuJoCo integrates the bodies and their contacts, and the hinges'
angles and speeds become the servos' shafts, so Present_Position/Velocity/Load read over the bus come from the
physics. The plant is driven by the servos' clock: every bus transaction steps the servos to "now" and the servos
step the plant (``servo.plant``), so on a simulated clock it runs in lockstep (as fast as the CPU allows) and on the
wall clock it is paced by it (it falls behind only if the CPU cannot keep up; :attr:`MujocoPlant.lag` says by how
much).

:func:`physics_twin` builds one from a profile: the MJCF of :mod:`robot.export` with torque motors, hinges mapped
onto the servos of the profile's simulated twin (:func:`robot.twin.simulated_twin`) through the profile's
calibration. Until every servo's torque is on the robot is held where it stands (as a person holds a robot while
it powers up); after that, :class:`Balance` watches it: contact forces under the soles, the centre of pressure and
its margin to the support polygon's edge, falls.
"""
from __future__ import annotations

import math
import time

import numpy as np

from drivers.protocols import protocol as protocol_row
from drivers.sim.firmware import Firmware

from .calibration import read_calibration
from .errors import RobotError
from .export.mjcf import mjcf
from .profile import CAN_PROTOCOLS, Profile
from .serial_group import default_calibration
from .twin import twin_buses

MAX_CATCH_UP = 0.05     # s of physics one call may run on the wall clock; beyond it, time is dropped (and counted)
OBSERVE_EVERY = 5       # physics steps between balance observations (5 ms); the contacts are summed every step
FALL_TILT = 1.0         # rad; a trunk tipped this far from upright has fallen
FALL_HEIGHT = 0.5       # share of the standing trunk height below which it has fallen
RELEASE = 0.5           # s over which the hand that held the robot while it powered up lets its weight go
HAND_DAMPING = 2.0      # N·m·s/rad: the hand steadies the trunk's turning while it lets go


class MujocoPlant:
    """``servos`` (SimServo) driving the hinges ``joints`` (names) of the MuJoCo ``model``, hinge angle q (rad) =
    (shaft ticks - ``offset``) / ``scale``. ``clock`` is the servos' clock."""

    def __init__(self, model, servos, joints, *, scale, offset, clock, hold_until_torque: bool = True,
                 max_catch_up: float | None = None, release: float = RELEASE):
        import mujoco

        self.mj = mujoco
        self.model, self.data = model, mujoco.MjData(model)
        self.firmware = Firmware(servos)
        self.servos = self.firmware.servos
        ids = [model.joint(n).id for n in joints]
        self.qadr = np.array([model.jnt_qposadr[j] for j in ids])
        self.dadr = np.array([model.jnt_dofadr[j] for j in ids])
        self.ctrl = np.array([_actuator_of(model, j) for j in ids])
        self.scale, self.offset = np.asarray(scale, float), np.asarray(offset, float)
        self.dt = float(model.opt.timestep)
        self.clock = clock
        self.max_catch_up = max_catch_up   # None: lockstep, every step taken however late (simulated time)
        self.t = clock()
        self.live = not hold_until_torque
        self.lag = 0.0          # s of simulated time dropped because the CPU could not keep up
        self.steps = 0
        self.busy = 0.0         # s of CPU time spent stepping (the real-time factor is simulated time / busy)
        self.simulated = 0.0    # s of physics stepped
        self.observers = []     # called with (plant) every OBSERVE_EVERY steps while live
        self.every_step = []    # called with (plant) after every step while live (keep them cheap)
        # Let go gently: the hand that held the robot while its servos powered up carries its weight, falling to
        # nothing over ``release`` s (and steadies the trunk's turning meanwhile), so the servos take the load up
        # as a person sets a robot down. Let go at once, every servo sags under the sudden load together and the
        # robot rocks onto its heels and toes (0.13 rad in the first 0.2 s on the shipped humanoid).
        self.release = float(release) if hold_until_torque else 0.0
        self.live_at = None
        self.holding = False
        self._weight = float(model.body_subtreemass[1] * -model.opt.gravity[2])
        self.data.qpos[self.qadr] = (np.array([s.shaft for s in self.servos]) - self.offset) / self.scale
        mujoco.mj_forward(model, self.data)
        for s in self.servos:
            s.plant = self

    def detach(self) -> None:
        """The servos move kinematically again."""
        for s in self.servos:
            if s.plant is self:
                s.plant = None

    def advance(self, now: float) -> None:
        """Step the physics up to ``now`` (the servos' clock), one firmware cycle per step."""
        if now <= self.t:
            return
        fw = self.firmware
        if not self.live:
            if all(s.mem[s._torque_addr] for s in self.servos):
                self.live = True   # from here on the robot stands on its own (once the hand has let go)
                self.live_at = self.t
                self.holding = self.release > 0.0
            else:
                self.t = now       # held still until every servo holds
                return
        n = int((now - self.t) / self.dt + 1e-9)
        if n <= 0:
            return
        cap = n if self.max_catch_up is None else max(1, int(self.max_catch_up / self.dt))
        if n > cap:
            self.lag += (n - cap) * self.dt
            self.t += (n - cap) * self.dt
            n = cap
        began = time.perf_counter()
        fw.refresh()
        m, d, step = self.model, self.data, self.mj.mj_step
        qadr, dadr, ctrl, scale, offset = self.qadr, self.dadr, self.ctrl, self.scale, self.offset
        for i in range(n):
            if self.holding:
                self._hand(self.t + i * self.dt)
            tau = fw.torques(d.qpos[qadr] * scale + offset, d.qvel[dadr] * scale, self.dt)
            d.ctrl[ctrl] = tau * np.sign(scale)
            step(m, d)
            self.steps += 1
            for ob in self.every_step:
                ob(self)
            if self.observers and self.steps % OBSERVE_EVERY == 0:
                for ob in self.observers:
                    ob(self)
        self.t += n * self.dt
        self.simulated += n * self.dt
        fw.show(d.qpos[qadr] * scale + offset, d.qvel[dadr] * scale)
        self.busy += time.perf_counter() - began

    def _hand(self, now: float) -> None:
        """The hand's force and torque on the trunk at ``now`` (see ``release``)."""
        d = self.data
        share = 1.0 - (now - self.live_at) / self.release
        if share <= 0.0:
            d.xfrc_applied[1] = 0.0
            self.holding = False
            return
        d.xfrc_applied[1, :3] = (0.0, 0.0, share * self._weight)
        # the free joint's angular velocity is in the trunk's frame; the applied torque is in the world's
        d.xfrc_applied[1, 3:] = -share * HAND_DAMPING * (d.xmat[1].reshape(3, 3) @ d.qvel[3:6])

    @property
    def real_time_factor(self) -> float | None:
        """Simulated seconds per second of CPU spent on the physics and firmware (the bus's cost not included)."""
        return self.simulated / self.busy if self.busy > 0 else None


def _actuator_of(model, joint_id: int) -> int:
    hits = [k for k in range(model.nu) if model.actuator_trnid[k][0] == joint_id]
    if not hits:
        raise RobotError(f"MuJoCo model: joint {model.joint(joint_id).name!r} has no actuator")
    return hits[0]


class Balance:
    """Watches a standing or walking robot: feet contact forces, centre of pressure (CoP), its margin to the edge
    of the support polygon (the convex hull of the sole contacts; positive inside), falls, and where the trunk went.

    The CoP is judged over each observation window (OBSERVE_EVERY physics steps, 5 ms): the floor's forces are
    summed at every 1 ms step, and a window's CoP is where their sum acts (sum of force x point over sum of force),
    against the hull of every sole contact the window saw. Why not the CoP of one step in five: the position loops'
    terms jump at every 10 ms control tick, and a landing sole's first corner takes its impact within a
    millisecond, so a one-step sample lands on such a spike or misses it by the phase of the sampling grid (the
    same walk's least margin read 9.2 mm on one phase of the 5 ms grid and 3.0 on another; benchmarks/RESULTS.md,
    session 8), and a moment that lasts a millisecond does not tip a robot. A foot rolled onto its edge stays on
    it for many windows and still reads as a margin near zero."""

    def __init__(self, plant: MujocoPlant, root: str, soles: list[str]):
        m = plant.model
        self.plant = plant
        self.root = m.body(root).id
        self.floor = m.geom("floor").id
        self.soles = {m.geom(s).id for s in soles}
        self.weight = float(m.body_subtreemass[self.root] * -m.opt.gravity[2])
        self.start = None
        self.height0 = None
        self.fell = False
        self.fell_at = None
        self.min_margin = math.inf
        self.margins = []
        self.peak_force = 0.0
        self.observed = 0
        self.start_t = self.end_t = None
        self.end = None           # trunk position when every servo let go (the run ended): the verdict stops there
        self._f = np.zeros(6)
        self._window_reset()
        plant.every_step.append(self.gather)
        plant.observers.append(self)

    def _window_reset(self) -> None:
        self._moment = np.zeros(2)     # sum of normal force x contact point over the window (N·m)
        self._force = 0.0              # sum of normal force (N)
        self._steps = 0
        self._points = []              # every sole contact point the window saw, (n, 2) per step

    def gather(self, plant: MujocoPlant) -> None:
        """One physics step's floor contacts into the window (every step, while judged)."""
        if self.end is not None or plant.holding or self.fell:
            return
        pts, forces = self.contacts()
        self._steps += 1
        if forces.size:
            total = float(forces.sum())
            self._moment += forces @ pts
            self._force += total
            self._points.append(pts)
            self.peak_force = max(self.peak_force, total)

    def trunk(self) -> tuple[np.ndarray, float]:
        """(position of the trunk, its tilt from upright in rad)."""
        d = self.plant.data
        up = d.xmat[self.root].reshape(3, 3)[:, 2]
        return d.xpos[self.root].copy(), float(math.acos(max(-1.0, min(1.0, up[2]))))

    def __call__(self, plant: MujocoPlant) -> None:
        if self.end is not None:
            return
        pos, tilt = self.trunk()
        if self.start is None:
            self.start, self.height0, self.start_t = pos, pos[2], plant.t
        if plant.holding:                    # still in the hand: not yet standing on its own, nothing to judge
            return
        if not plant.firmware.on.any():      # the safe state at the end of a run: what a limp robot does next
            self.end, self.end_t = pos, plant.t   # is not the walk's doing
            return
        self.observed += 1
        self.end_t = plant.t
        if self.fell:
            return
        if tilt > FALL_TILT or pos[2] < FALL_HEIGHT * self.height0 or self._touches_floor():
            self.fell, self.fell_at = True, plant.t
            return
        moment, force, steps, points = self._moment, self._force, self._steps, self._points
        self._window_reset()
        if steps == 0 or force < 0.2 * self.weight * steps:
            return                 # nothing gathered, or (nearly) in the air: no support to judge
        margin = polygon_margin(moment / force, np.vstack(points))
        self.margins.append(margin)
        self.min_margin = min(self.min_margin, margin)

    def _touches_floor(self) -> bool:
        """Anything but a sole on the floor (a knee, a hand) counts as a fall."""
        d = self.plant.data
        for i in range(d.ncon):
            c = d.contact[i]
            g = c.geom2 if c.geom1 == self.floor else c.geom1 if c.geom2 == self.floor else None
            if g is not None and g not in self.soles:
                return True
        return False

    def contacts(self) -> tuple[np.ndarray, np.ndarray]:
        """(the floor contact points pressed now (N, 2), their normal forces (N,), N)."""
        m, d = self.plant.model, self.plant.data
        pts, forces = [], []
        for i in range(d.ncon):
            c = d.contact[i]
            if self.floor not in (c.geom1, c.geom2):
                continue
            self.plant.mj.mj_contactForce(m, d, i, self._f)
            if self._f[0] > 0:
                pts.append(c.pos[:2].copy())
                forces.append(self._f[0])
        if not forces:
            return np.zeros((0, 2)), np.zeros(0)
        return np.array(pts), np.array(forces)

    def distance(self) -> float:
        """m the trunk moved over the floor since the watch began."""
        if self.start is None:
            return 0.0
        pos = self.end if self.end is not None else self.trunk()[0]
        return float(np.linalg.norm(pos[:2] - self.start[:2]))

    def speed(self) -> float:
        """m/s over the floor from the first observation to the last one judged."""
        if self.start_t is None or not self.end_t or self.end_t <= self.start_t:
            return 0.0
        return self.distance() / (self.end_t - self.start_t)

    def summary(self) -> dict:
        since = None if self.fell_at is None else round(self.fell_at - self.start_t, 3)
        return {"fell": self.fell, "fell_after_s": since,
                "distance_m": round(self.distance(), 4), "speed_mps": round(self.speed(), 4),
                "min_cop_margin_m": None if not self.margins else round(float(self.min_margin), 5) + 0.0,
                "cop_margin_p05_m": None if not self.margins else round(float(np.percentile(self.margins, 5)), 5) + 0.0,
                "peak_contact_force_n": round(self.peak_force, 2), "weight_n": round(self.weight, 2)}


def polygon_margin(point: np.ndarray, pts: np.ndarray) -> float:
    """Signed distance (m) from ``point`` to the edge of the convex hull of ``pts`` (N, 2): positive inside; a hull
    of fewer than 3 corners (an edge, a point) has no inside, so the margin is minus the distance to it."""
    hull = convex_hull(pts)
    if len(hull) < 3:
        if len(hull) == 0:
            return -math.inf
        if len(hull) == 1:
            return -float(np.linalg.norm(point - hull[0]))
        return -_segment_distance(point, hull[0], hull[1])
    best = math.inf
    for a, b in zip(hull, np.roll(hull, -1, axis=0)):
        e = b - a
        inside = (e[0] * (point[1] - a[1]) - e[1] * (point[0] - a[0])) / (np.linalg.norm(e) + 1e-15)
        best = min(best, inside)       # counter-clockwise hull: positive left of every edge
    return float(best)


def _segment_distance(p, a, b) -> float:
    e = b - a
    t = np.clip(np.dot(p - a, e) / (np.dot(e, e) + 1e-15), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * e)))


def convex_hull(pts: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (Andrew's monotone chain) of (N, 2) points."""
    p = sorted(set(map(tuple, np.round(np.asarray(pts, float), 9))))
    if len(p) <= 2:
        return np.array(p).reshape(-1, 2)

    def half(points):
        out = []
        for q in points:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (q[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (q[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(q)
        return out

    lower, upper = half(p), half(reversed(p))
    return np.array(lower[:-1] + upper[:-1])


def physics_twin(profile: Profile, twin: Profile, *, clock, hold_until_torque: bool = True, paced: bool = False,
                 start=None) -> tuple[MujocoPlant, Balance]:
    """MuJoCo under ``twin``'s simulated servos (``twin = simulated_twin(profile, clock=...)``; its buses must run on
    ``clock``): the plant and its balance watch. The robot starts standing on the floor in the pose its servos are
    in. ``paced``: ``clock`` is the wall clock, and a plant that falls behind drops time rather than catching up
    (:attr:`MujocoPlant.lag`). ``start`` (A,) rad: the pose the robot is set down in (its servos' shafts turned
    there by hand before torque comes on); default the pose its servos are in."""
    import mujoco

    model = mujoco.MjModel.from_xml_string(mjcf(profile, actuators="motor"))
    buses = twin_buses(twin)
    cals = read_calibration(profile)
    servos, scale, offset = [], [], []
    for a in profile.actuators:
        bus = buses.get(a.bus)
        if bus is None:
            raise RobotError(f"actuator {a.name!r}: the physics twin drives serial servos only (bus {a.bus!r} is "
                             f"{profile.buses[a.bus].protocol})", profile.path)
        servo = bus.servo(a.id)
        proto = profile.buses[a.bus].protocol
        cal = cals.get(a.name) or default_calibration(proto, a.model or protocol_row(proto).default_model)
        # hinge angle -> the reading the calibration expects -> the servo's raw shaft (homing offset, drive mode)
        read0 = cal.zero
        read1 = cal.zero + cal.direction * 0.01 * cal.ticks_per_rev / (2 * math.pi)
        s0, s1 = servo._goal_to_shaft(read0), servo._goal_to_shaft(read1)
        servos.append(servo)
        scale.append((s1 - s0) / 0.01)
        offset.append(s0)
    if start is not None:
        pose = np.asarray(start, float).reshape(len(servos))
        for servo, k, b, q in zip(servos, scale, offset, pose):
            servo.shaft = float(b + k * q)
            servo.step(force=True)          # its Present registers show where the hand put it
    joints = [a.name for a in profile.actuators]
    plant = MujocoPlant(model, servos, joints, scale=scale, offset=offset, clock=clock,
                        hold_until_torque=hold_until_torque, max_catch_up=MAX_CATCH_UP if paced else None)
    _stand_on_floor(plant)
    soles = [model.geom(g).name for g in range(model.ngeom) if model.geom(g).name.endswith("_sole")]
    return plant, Balance(plant, model.body(1).name, soles)


def position_stiffness(profile: Profile) -> np.ndarray:
    """(A,) N·m/rad: each actuator's position-loop stiffness for small errors at its nominal supply, from the P gain
    the profile writes at enable (``position_p_gain``) or the servo's factory value, by the same law the twin's
    firmware runs (:mod:`drivers.sim.firmware`); infinite for actuators that are not serial servos (CAN drives).
    What a planner needs to know how far a joint gives under a load (error = torque / stiffness)."""
    from drivers.models import get_model
    from drivers.sim.firmware import law_for

    out = np.full(len(profile.actuators), np.inf)
    for k, a in enumerate(profile.actuators):
        proto = profile.buses[a.bus].protocol
        if proto in CAN_PROTOCOLS:
            continue
        try:
            model = get_model(a.model or protocol_row(proto).default_model)
        except Exception:           # a model this toolkit has no control table for: not judged
            continue
        law = law_for(model)
        p = float(a.gains.get("position_p_gain", model.default(law.p_reg)))
        kp_pwm = law.pwm_full / max(p, 1.0) if law.p_inverse else p * law.p_scale
        out[k] = kp_pwm * model.ticks_per_rev / (2 * math.pi) * model.stall_torque / law.pwm_full
    return out


def _stand_on_floor(plant: MujocoPlant) -> None:
    """Lower or raise the floating trunk so the lowest sole corner touches the floor."""
    m, d = plant.model, plant.data
    lowest = math.inf
    for g in range(m.ngeom):
        if not m.geom(g).name.endswith("_sole"):
            continue
        half = m.geom_size[g]
        rot = d.geom_xmat[g].reshape(3, 3)
        for corner in np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).T.reshape(-1, 3):
            lowest = min(lowest, float((d.geom_xpos[g] + rot @ (corner * half))[2]))
    if math.isfinite(lowest):
        d.qpos[2] -= lowest
        plant.mj.mj_forward(m, d)


__all__ = ["Balance", "MujocoPlant", "convex_hull", "physics_twin", "polygon_margin", "position_stiffness"]
