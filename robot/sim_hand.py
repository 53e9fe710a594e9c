"""Stands in for the person at a simulated puppet: moves each servo's horn by hand along a slow wave.

Only servos on a ``sim://`` bus are moved; on real hardware a person moves the arm and this does nothing.
"""
from __future__ import annotations

import math

from .profile import Profile


class SimHand:
    """``hand(t)`` puts every simulated puppet servo where a slow sine wave (one per joint) has it at time ``t``."""

    def __init__(self, profile: Profile, motion_scale: float = 1.0):
        self.servos = []
        for a in profile.actuators:
            spec = profile.buses[a.bus]
            if not spec.port.startswith("sim://"):
                continue
            import drivers.sim as sim   # only a simulated bus needs the simulator

            lo, hi = max(a.lower, -1.2), min(a.upper, 1.2)
            mid, amp = 0.5 * (lo + hi), 0.45 * (hi - lo) * motion_scale
            self.servos.append((sim.bus_for_url(spec.port).servo(a.id), mid, amp, 0.3 + 0.1 * len(self.servos)))

    def __call__(self, t: float) -> None:
        for servo, mid, amp, hz in self.servos:
            servo.move_by_hand(mid + amp * math.sin(2 * math.pi * hz * t))
