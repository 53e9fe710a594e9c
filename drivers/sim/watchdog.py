"""A simulated servo's bus watchdog (Dynamixel X ``Bus_Watchdog``): a host that stops talking stops the motor.

While torque is on and the register holds 1..127, a servo that hears no instruction packet for that many units
(``Behaviour.watchdog_unit``, 20 ms on X) stops where it is: its goals become its present values, the register
reads 0xFF, and goal writes are refused until the host writes 0 to it. Torque stays on, so the motor holds.
Time is the servo's clock (the simulator's, a fake one in tests), so a test sees exactly when it fired.

Mixed into :class:`~.servo.SimServo`: it calls :meth:`heard` for every packet addressed to the servo (or broadcast)
and :meth:`_watchdog_due` from each physics step.
"""
from __future__ import annotations

TRIPPED = 0xFF   # what the register reads once it fired ("-1" in tools that show it signed)


class BusWatchdog:
    _wd_addr: int | None = None
    _wd_due: float | None = None          # servo-clock time at which it fires, None while disarmed
    _last_heard = 0.0
    watchdog_fired_at: float | None = None   # servo-clock time it last fired (for tests and summaries)

    def _plan_watchdog(self) -> None:
        b = self.behaviour
        self._wd_addr = self.a[b.watchdog_reg] if b.watchdog_reg in self.a else None
        self._wd_unit = b.watchdog_unit
        self._wd_goals = tuple((self._regs[n].addr, self._regs[n].size) for n in b.watchdog_goals if n in self._regs)

    def heard(self, now: float) -> None:
        """An instruction packet for this servo arrived at ``now`` (servo clock): the watchdog starts over."""
        self._last_heard = now
        if self._wd_addr is not None:
            self._rearm_watchdog()

    def _rearm_watchdog(self) -> None:
        v = self.mem[self._wd_addr]
        armed = 0 < v < TRIPPED and self.mem[self._torque_addr]
        self._wd_due = self._last_heard + v * self._wd_unit if armed else None

    @property
    def watchdog_tripped(self) -> bool:
        return self._wd_addr is not None and self.mem[self._wd_addr] == TRIPPED

    def _trip_watchdog(self, when: float) -> None:
        """Stop here and hold: goals := present values, register := 0xFF (called with the physics at ``when``)."""
        self._wd_due = None
        if not self.mem[self._torque_addr]:
            return
        self.watchdog_fired_at = when
        self.target = self.shaft
        self.vel = 0.0
        self.mem[self._wd_addr] = TRIPPED
        self.set("Goal_Position", round(self.present_ticks()))
        gv = self.behaviour.goal_velocity_reg
        if gv in self._regs and gv != "Goal_Position":
            self.set(gv, 0)

    def _watchdog_refuses(self, addr: int, end: int, data: bytes) -> bool:
        """Whether a write of ``data`` at ``addr`` is refused because the watchdog fired: goals until 0 is written to
        the register, and any other value written to it first."""
        if not self.watchdog_tripped:
            return False
        wd = self._wd_addr
        if addr <= wd < end and data[wd - addr] != 0:
            return True
        return any(addr < a + n and a < end for a, n in self._wd_goals) and not addr <= wd < end
