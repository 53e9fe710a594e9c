"""MIT-mode CAN motors (Damiao DM, CubeMars AK, ...) as an :class:`~robot.actuator.ActuatorGroup`.

Every goal becomes an MIT command ``(p = goal, v = 0, kp, kd, t = 0)`` with the actuator's gains, so the motor's own
PD loop holds the joint between goals. Torque off is "exit motor mode"; the "hold" safe state holds the present
position with the profile's gains instead. The bus options a profile gives (``spec.options``):

    interface = "socketcan"   # any python-can interface; "virtual" or "udp_multicast" for simulated motors
    channel = "can0"
    bitrate = 1000000
    vendor = "damiao-dm4310"  # the model of actuators that name none
    kp = 30.0                 # N*m/rad and N*m*s/rad, unless an actuator's own options give them
    kd = 1.0
    master_id = 0             # optional: one shared reply id (else reply id = motor id + reply_id_offset)
    reply_id_offset = 128     # optional, default the vendor row's (0x80)
    timeout = 0.02            # s to wait for a round of replies
    max_missed = 3            # rounds a motor may miss before the group stops with an error naming it
    simulate = true           # start simulated motors on this interface and channel, in this process
    ranges = { t_max = 7.0 }  # optional: narrow the vendor rows (p_max v_max t_max kp_max kd_max)

and per actuator (``actuator.options``): ``kp``, ``kd``, ``ranges`` (its own, over the bus's).
"""
from __future__ import annotations

import time

import numpy as np

from drivers.can import CanError, Command, MitBus, vendor as vendor_row
from drivers.can.sim import SimMitBus

from .actuator import ActuatorState
from .can_base import CanGroupBase
from .errors import RobotError


class MitGroup(CanGroupBase):
    def __init__(self, spec, actuators, safe_state: str = "torque_off", clock=time.monotonic, *, bus=None):
        opts = self._configure(spec, actuators, safe_state, clock)
        try:
            rows = {}
            for a in self.actuators:
                model = getattr(a, "model", "") or opts.get("vendor")
                if not model:
                    raise RobotError(f"{a.name}: no model; give the actuator a model or the bus a vendor")
                rows[int(a.id)] = vendor_row(model, self.option(a, "ranges", opts))
        except CanError as e:
            raise RobotError(f"bus {self.name!r}: {e}") from None
        self.kp, self.kd = self._gains(opts)
        self.max_missed = int(opts.get("max_missed", 3))
        self._missed = np.zeros(len(self.ids), int)
        self._state = ActuatorState.unknown(len(self.ids))
        self._sim = None
        if opts.get("simulate") and bus is None:
            self._sim = SimMitBus(opts.get("interface", "virtual"), opts.get("channel"), rows, self.ids,
                                  master_id=opts.get("master_id"), reply_id_offset=opts.get("reply_id_offset")).start()
        try:
            self.bus = MitBus(rows, interface=opts.get("interface", "virtual"), channel=opts.get("channel"),
                              bitrate=int(opts.get("bitrate", 1_000_000)), master_id=opts.get("master_id"),
                              reply_id_offset=opts.get("reply_id_offset"), timeout=float(opts.get("timeout", 0.02)),
                              bus=bus)
        except CanError as e:
            if self._sim is not None:
                self._sim.close()
            raise RobotError(f"bus {self.name!r}: {e}") from None

    def _gains(self, opts) -> tuple[np.ndarray, np.ndarray]:
        kp, kd = [], []
        for a in self.actuators:
            for key, out in (("kp", kp), ("kd", kd)):
                value = self.option(a, key, opts)
                if value is None:
                    raise RobotError(f"{a.name}: no {key}; give it in the actuator's or the bus's options "
                                     f"(MIT motors hold their joints with these gains)")
                if not float(value) >= 0:
                    raise RobotError(f"{a.name}: {key} must be >= 0, got {value}")
                out.append(float(value))
        return np.array(kp), np.array(kd)

    # -- replies -> state
    def _absorb(self, replies: dict, t: float) -> ActuatorState:
        """Fold a round of replies into the state; motors that did not answer keep NaN this round."""
        s = ActuatorState.unknown(len(self.ids), t=t)
        for k, i in enumerate(self.ids):
            r = replies.get(i)
            if r is None:
                continue
            row = self.bus.motors[i]
            s.position[k], s.velocity[k], s.effort[k] = r.p, r.v, r.t
            s.temperature[k] = r.t_rotor if r.t_rotor == r.t_rotor else r.t_mos
            s.error[k] = r.err
            if row.is_fault(r.err):
                s.faults[self.names[k]] = row.describe(r.err)
        self._state = s
        return s

    def _silent(self, replies: dict) -> list[str]:
        return [n for n, i in zip(self.names, self.ids) if i not in replies]

    def _poll(self) -> dict:
        """A round of replies without changing what the motors do: the last commands again while torque is on,
        exit-motor-mode (already the state) while it is off."""
        if self.torque_on and self.limits.last_goal is not None:
            return self.bus.command(self._commands(self.limits.last_goal))
        return self.bus.disable(self.ids)

    def _commands(self, goal) -> dict:
        return {i: Command(p=float(g), kp=float(kp), kd=float(kd))
                for i, g, kp, kd in zip(self.ids, goal, self.kp, self.kd)}

    # -- the interface
    def check(self) -> list[dict]:
        replies = self._poll()
        silent = self._silent(replies)
        if silent:
            raise RobotError(f"bus {self.name!r}: no reply from {', '.join(silent)}; check power, wiring, "
                             f"bitrate and CAN ids")
        s = self._absorb(replies, self.limits.clock())
        return [{"name": n, "id": i, "model": self.bus.motors[i].name, "position": float(s.position[k]),
                 "error": self.bus.motors[i].describe(int(s.error[k]))}
                for k, (n, i) in enumerate(zip(self.names, self.ids))]

    def read(self) -> np.ndarray:
        return self.read_state().position

    def read_state(self) -> ActuatorState:
        return self._absorb(self._poll(), self.limits.clock())

    def enable(self) -> None:
        replies = self.bus.enable(self.ids)
        silent = self._silent(replies)
        s = self._absorb(replies, self.limits.clock())
        if silent or s.faults:
            self.bus.disable(self.ids)
            why = [f"{n}: no reply" for n in silent] + [f"{n}: {f}" for n, f in s.faults.items()]
            raise RobotError(f"bus {self.name!r}: cannot enable ({'; '.join(why)}); nothing moved")
        present = s.position
        # The first command holds where the joints are, so motor mode never starts with a jump.
        self.bus.command(self._commands(present))
        self.torque_on = True
        self._missed[:] = 0
        self.limits.sent(np.clip(present, self.limits.lower, self.limits.upper), None)

    def send(self, goal: np.ndarray) -> None:
        replies = self.bus.command(self._commands(goal))
        self._absorb(replies, self.limits.clock())
        answered = np.array([i in replies for i in self.ids])
        self._missed = np.where(answered, 0, self._missed + 1)
        if self.bus.clamped:
            self.notes = list(dict.fromkeys(self.notes + self.bus.clamped))
        if self._state.faults:
            raise RobotError(f"bus {self.name!r}: " + "; ".join(f"{n} reports {f}" for n, f in
                                                                  self._state.faults.items()))
        gone = [n for n, m in zip(self.names, self._missed) if m >= self.max_missed]
        if gone:
            raise RobotError(f"bus {self.name!r}: {', '.join(gone)} stopped answering ({self.max_missed} commands "
                             f"without a reply); check power and wiring")

    def disable(self) -> None:
        pending = list(self.ids)
        for _ in range(3):              # a lost frame must not leave torque on
            replies = self.bus.disable(pending)
            pending = [i for i in pending if i not in replies or replies[i].err == self.bus.motors[i].codes.get(
                "enabled")]
            if not pending:
                break
        self.torque_on = False
        if pending:
            names = [n for n, i in zip(self.names, self.ids) if i in pending]
            raise RobotError(f"bus {self.name!r}: {', '.join(names)} did not confirm torque off; cut their power")

    def safe(self) -> None:
        if self.safe_state == "hold" and self.torque_on:
            present = self._absorb(self._poll(), self.limits.clock()).position
            hold = np.where(np.isfinite(present), present, self.limits.last_goal)
            self.bus.command(self._commands(hold))
            return
        super().safe()

    def faults(self) -> dict[str, str]:
        return dict(self._state.faults)

    def torque_enabled(self) -> np.ndarray:
        """From each motor's reply: 1 in motor mode, 0 out of it, NaN silent. MIT mode has no read-only query, so
        with torque off the question is exit-motor-mode again (the state it is in); with torque on the last
        replies answer."""
        replies = self.bus.disable(self.ids) if not self.torque_on else None
        out = np.full(len(self.ids), np.nan)
        for k, i in enumerate(self.ids):
            enabled = self.bus.motors[i].codes.get("enabled")
            if replies is not None:
                r = replies.get(i)
                if r is not None:
                    out[k] = 1.0 if r.err == enabled else 0.0
            elif np.isfinite(self._state.position[k]):
                out[k] = 1.0 if self._state.error[k] == enabled else 0.0
        return out

    def close(self) -> None:
        try:
            self.bus.close()
        finally:
            if self._sim is not None:
                self._sim.close()
                self._sim = None

    @property
    def sim(self):
        """The simulated motors when ``simulate = true`` (None on real hardware)."""
        return self._sim
