"""What the CAN groups share: a profile bus spec and its actuators turned into names, ids, limits and options."""
from __future__ import annotations

from .actuator import SAFE_STATES, ActuatorGroup
from .errors import RobotError
from .limits import Limits


class CanGroupBase(ActuatorGroup):
    def _configure(self, spec, actuators, safe_state: str, clock) -> dict:
        """Set names, ids, limits and the safe state; returns the bus options (a copy)."""
        if safe_state not in SAFE_STATES:
            raise RobotError(f"safe_state must be one of {', '.join(SAFE_STATES)}, got {safe_state!r}")
        self.name = spec.name
        self.actuators = list(actuators)
        self.names = [a.name for a in self.actuators]
        self.ids = [int(a.id) for a in self.actuators]
        if len(set(self.ids)) != len(self.ids):
            dup = next(i for i in self.ids if self.ids.count(i) > 1)
            raise RobotError(f"bus {self.name!r}: two actuators share CAN id {dup}")
        self.safe_state = safe_state
        self.notes = []
        self.limits = Limits(self.names, [a.lower for a in self.actuators], [a.upper for a in self.actuators],
                             [a.max_velocity for a in self.actuators], clock=clock)
        return dict(getattr(spec, "options", {}) or {})

    def option(self, actuator, key, bus_options: dict, default=None):
        """An actuator's own option, else the bus's, else ``default``."""
        own = getattr(actuator, "options", {}) or {}
        return own.get(key, bus_options.get(key, default))
