"""The CAN actuator groups by protocol, for the hardware assembly: ``can_group(spec, actuators, ...)``.

``spec.protocol`` picks the group: ``"mit-can"`` -> :class:`~robot.mit_group.MitGroup` (Damiao, CubeMars, ...),
``"canopen"`` -> :class:`~robot.cia402_group.Cia402Group` (CiA 402 drives). The option keys each reads are listed in
their modules' docstrings.
"""
from __future__ import annotations

import time

from .cia402_group import Cia402Group
from .errors import RobotError
from .mit_group import MitGroup

GROUPS = {"mit-can": MitGroup, "canopen": Cia402Group}


def can_group(spec, actuators, safe_state: str = "torque_off", clock=time.monotonic):
    cls = GROUPS.get(spec.protocol)
    if cls is None:
        raise RobotError(f"bus {spec.name!r}: protocol {spec.protocol!r} is not a CAN protocol "
                         f"({' | '.join(GROUPS)})")
    return cls(spec, actuators, safe_state=safe_state, clock=clock)


__all__ = ["GROUPS", "MitGroup", "Cia402Group", "can_group"]
