"""CANopen CiA 402 position drives as an :class:`~robot.actuator.ActuatorGroup`.

Goals go out in cyclic synchronous position mode (RPDO1 + SYNC each goal, TPDO1 back) or, with ``mode = "pp"``,
as profile-position set-points. Torque off is Switch On Disabled; "hold" keeps Operation Enabled with the present
position as the target. The bus options a profile gives (``spec.options``):

    interface = "socketcan"   # any python-can interface; "virtual" for simulated drives
    channel = "can0"
    bitrate = 1000000
    counts_per_rev = 131072   # encoder counts per joint revolution, unless an actuator's options give its own
    mode = "csp"              # csp (cyclic synchronous position) | pp (profile position)
    heartbeat_ms = 100        # the drives' heartbeat, watched on every goal (0: not watched)
    eds = "drive.eds"         # optional: the drives' EDS instead of the built-in CiA 402 dictionary
    max_missed = 3            # SYNC rounds a drive may miss before the group stops naming it
    simulate = true           # start simulated drives on this interface and channel, in this process

and per actuator (``actuator.options``): ``counts_per_rev``, ``zero_counts`` (the count that reads as 0 rad).
"""
from __future__ import annotations

import math
import time

import numpy as np

from drivers.can import CanError
from drivers.can.cia402 import Cia402Bus
from drivers.can.cia402_states import state_of
from drivers.can.sim.cia402_drive import SimCia402Drive

from .actuator import ActuatorState
from .can_base import CanGroupBase
from .errors import RobotError

MODES = {"csp": "cyclic_synchronous_position", "pp": "profile_position"}


class Cia402Group(CanGroupBase):
    def __init__(self, spec, actuators, safe_state: str = "torque_off", clock=time.monotonic, *, bus=None):
        opts = self._configure(spec, actuators, safe_state, clock)
        mode = opts.get("mode", "csp")
        if mode not in MODES:
            raise RobotError(f"bus {self.name!r}: mode must be csp or pp, got {mode!r}")
        self.mode = mode
        scale, zero = [], []
        for a in self.actuators:
            cpr = self.option(a, "counts_per_rev", opts)
            if not cpr or float(cpr) <= 0:
                raise RobotError(f"{a.name}: no counts_per_rev; give the encoder counts per joint revolution in the "
                                 f"actuator's or the bus's options")
            scale.append(float(cpr) / (2 * math.pi))
            zero.append(float(self.option(a, "zero_counts", {}, 0)))
        self.counts_per_rad, self.zero = np.array(scale), np.array(zero)
        self.max_missed = int(opts.get("max_missed", 3))
        self._missed = np.zeros(len(self.ids), int)
        self._sims = []
        interface, channel = opts.get("interface", "virtual"), opts.get("channel")
        if opts.get("simulate") and bus is None:
            self._sims = [SimCia402Drive(i, interface=interface, channel=channel) for i in self.ids]
        try:
            self.bus = Cia402Bus(self.ids, interface=interface, channel=channel,
                                 bitrate=int(opts.get("bitrate", 1_000_000)), eds=opts.get("eds"),
                                 heartbeat_ms=int(opts.get("heartbeat_ms", 100)), bus=bus)
            self.bus.setup()
        except CanError as e:
            self._close_sims()
            raise RobotError(f"bus {self.name!r}: {e}") from None

    def _counts(self, rad) -> dict:
        return {i: int(round(c)) for i, c in zip(self.ids, np.asarray(rad) * self.counts_per_rad + self.zero)}

    def _rad(self, counts) -> np.ndarray:
        return (np.asarray(counts, float) - self.zero) / self.counts_per_rad

    def _each(self, fn) -> list:
        """``fn(node id)`` for every drive; failures are gathered into one error naming the actuators."""
        out, bad = [], []
        for n, i in zip(self.names, self.ids):
            try:
                out.append(fn(i))
            except CanError as e:
                bad.append(f"{n}: {e}")
        if bad:
            raise RobotError(f"bus {self.name!r}: " + "; ".join(bad))
        return out

    def check(self) -> list[dict]:
        states = self._each(self.bus.state)
        pos = self._rad(self._each(self.bus.position))
        return [{"name": n, "id": i, "model": getattr(a, "model", ""), "state": s, "position": float(p)}
                for n, i, a, s, p in zip(self.names, self.ids, self.actuators, states, pos)]

    def read(self) -> np.ndarray:
        return self.read_state().position

    def read_state(self) -> ActuatorState:
        t = self.limits.clock()
        s = ActuatorState.unknown(len(self.ids), t=t)
        if self.torque_on and self.mode == "csp" and self.limits.last_goal is not None:
            got = self.bus.cycle(self._counts(self.limits.last_goal))
            for k, i in enumerate(self.ids):
                if i in got:
                    s.position[k] = (got[i][1] - self.zero[k]) / self.counts_per_rad[k]
                    s.error[k] = 1 if state_of(got[i][0]) == "FAULT" else 0
        else:
            s.position[:] = self._rad(self._each(self.bus.position))
        s.faults = self.faults()
        return s

    def enable(self) -> None:
        faults = self.faults()
        if faults:
            raise RobotError(f"bus {self.name!r}: cannot enable ({'; '.join(f'{n}: {f}' for n, f in faults.items())})")
        try:
            self._each(lambda i: self.bus.enable(i, MODES[self.mode]))
        except RobotError:
            self._each(self.bus.disable)
            raise
        self.torque_on = True
        self._missed[:] = 0
        self.hold_present()

    def _watch(self) -> None:
        try:
            self.bus.check_alive()
            self.bus.raise_faults()
        except CanError as e:
            raise RobotError(f"bus {self.name!r}: {e}") from None

    def send(self, goal: np.ndarray) -> None:
        self._watch()
        targets = self._counts(goal)
        if self.mode == "pp":
            self._each(lambda i: self.bus.move(i, targets[i]))
            return
        got = self.bus.cycle(targets)
        answered = np.array([i in got for i in self.ids])
        self._missed = np.where(answered, 0, self._missed + 1)
        faulted = [n for n, i in zip(self.names, self.ids) if i in got and state_of(got[i][0]) == "FAULT"]
        if faulted:
            self._watch()
            raise RobotError(f"bus {self.name!r}: {', '.join(faulted)} in FAULT")
        gone = [n for n, m in zip(self.names, self._missed) if m >= self.max_missed]
        if gone:
            raise RobotError(f"bus {self.name!r}: {', '.join(gone)} stopped answering SYNC ({self.max_missed} "
                             f"rounds); check power and wiring")

    def disable(self) -> None:
        self.torque_on = False
        self._each(self.bus.disable)

    def safe(self) -> None:
        if self.safe_state == "hold" and self.torque_on:
            present = self._rad(self._each(self.bus.position))
            if self.mode == "pp":
                targets = self._counts(present)
                self._each(lambda i: self.bus.move(i, targets[i]))
            else:
                self.bus.cycle(self._counts(present))
            return
        super().safe()

    def faults(self) -> dict[str, str]:
        out = {}
        for n, i in zip(self.names, self.ids):
            errs = [e for e in self.bus.emergencies[i] if e.code]
            if errs:
                out[n] = f"emergency 0x{errs[-1].code:04X} ({errs[-1].get_desc() or 'vendor specific'})"
        return out

    def torque_enabled(self) -> np.ndarray:
        """1 where a drive reports OPERATION ENABLED, 0 in any other state, NaN where it did not answer."""
        out = np.full(len(self.ids), np.nan)
        for k, i in enumerate(self.ids):
            try:
                out[k] = 1.0 if self.bus.state(i) == "OPERATION ENABLED" else 0.0
            except Exception:   # a silent drive: unknown, which the exit path reports
                continue
        return out

    def reset_faults(self) -> None:
        """Clear the drives' faults (their causes gone); they are then torque off."""
        self._each(self.bus.fault_reset)

    def _close_sims(self) -> None:
        for sim in self._sims:
            sim.close()
        self._sims = []

    def close(self) -> None:
        try:
            self.bus.close()
        finally:
            self._close_sims()

    @property
    def sims(self) -> list:
        """The simulated drives when ``simulate = true`` (empty on real hardware)."""
        return self._sims
