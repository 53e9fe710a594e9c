"""Which reply answers which request: the replies a bus gave up waiting for, which may still come.

A servo's status packet names the servo, not the request: a read of Profile_Velocity and a read of
Present_Position from one servo are answered by packets of the same shape. A reply that comes after the host gave
up on it can arrive during a later transaction of the same shape and would read as that one's answer, with no
error (a simulated late reply: 5 in 400 group reads returned another register's value).

So a bus notes, per (servo ID, reply size), when a reply it gave up on stops being worth waiting for (the request's
time plus :data:`LATE_HORIZON`). Before a request that such a late reply could be mistaken for, it drains the port
until then, and only then sends. Replies of another size are never mistaken (the bus checks the size and the ID),
so they cost nothing; a request for a shape nobody owes is not held up at all.
"""
from __future__ import annotations

import time

#: s after which a reply given up on is lost, not late: longer than any reply a servo, an adapter's latency timer
#: (16 ms at most) or a loaded host holds back; a bus waits this long at most, once, after a reply went missing
LATE_HORIZON = 0.1


class OwedReplies:
    """Replies given up on, by (servo ID, parameter bytes): the time until which each may still arrive."""

    def __init__(self, clock=time.monotonic, horizon: float = LATE_HORIZON):
        self.clock, self.horizon = clock, horizon
        self._until: dict[tuple[int, int], float] = {}

    def __bool__(self) -> bool:
        return bool(self._until)

    def missed(self, key: tuple[int, int]) -> None:
        """A reply of this shape did not come in time: it may still, until the horizon."""
        self._until[key] = self.clock() + self.horizon

    def paid(self, key: tuple[int, int]) -> None:
        """A late reply of this shape arrived (and was dropped): nothing more is owed."""
        self._until.pop(key, None)

    def hold_until(self, keys) -> float | None:
        """When a request expecting replies of these shapes may be sent (None: now); expired entries go."""
        now, latest = self.clock(), None
        for key in keys:
            until = self._until.get(key)
            if until is None:
                continue
            if until <= now:
                del self._until[key]
            elif latest is None or until > latest:
                latest = until
        return latest

    def clear(self, keys) -> None:
        for key in keys:
            self._until.pop(key, None)
