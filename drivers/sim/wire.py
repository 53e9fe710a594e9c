"""The return half of a half-duplex wire: queued replies and when each byte of them has arrived at the host.

With timing on, a byte takes 10 bit times (start, 8 data, stop) at the baud, a request occupies the wire before the
servos can answer, and each reply starts after the servo's return delay; without timing every byte has arrived as
soon as it is queued, and the software cost is a deque append.
"""
from __future__ import annotations

import time
from collections import deque

#: how long before a due time :func:`wait_until` stops sleeping and spins: time.sleep overshoots by 50-100 us on
#: a loaded VM, which at 1 Mbaud is 5 to 10 bytes of wire time and would cost a timed bus 10 % of its rate
SPIN_S = 250e-6


def wait_until(due: float, clock=time.perf_counter) -> None:
    """Block until ``clock()`` reaches ``due`` (s): sleep most of the way, spin the last :data:`SPIN_S`."""
    left = due - clock()
    if left > SPIN_S:
        time.sleep(left - SPIN_S)
    while clock() < due:
        pass


class Wire:
    def __init__(self, clock, baud: int, timing: bool):
        self.clock = clock
        self.baud = int(baud)
        self.timing = bool(timing)
        self.free_at = 0.0                 # when the wire is next idle (wire clock, s)
        self.segments: deque = deque()     # [bytes, t_first_byte_done, byte_time], oldest first
        self.arrived = bytearray()

    @property
    def byte_time(self) -> float:
        return 10.0 / self.baud

    def transmit(self, n: int, at: float | None = None) -> float:
        """The host sends ``n`` bytes now (or at ``at``); returns when the last one has reached the servos."""
        if not self.timing:
            return 0.0
        start = max(self.clock() if at is None else at, self.free_at)
        self.free_at = start + n * self.byte_time
        return self.free_at

    def reply(self, data: bytes, start: float, late: float = 0.0) -> float:
        """Queue a reply that starts at ``start`` (after its return delay); returns when it has finished."""
        if not self.timing:
            if late:
                self.segments.append([data, self.clock() + late, 0.0])
            else:
                self._flush()
                self.arrived += data
            return 0.0
        bt = self.byte_time
        start = max(start, self.free_at)
        end = start + len(data) * bt
        self.free_at = end
        self.segments.append([data, start + bt + late, bt])
        return end

    def _flush(self, now: float | None = None) -> None:
        segs = self.segments
        if not segs:
            return
        now = self.clock() if now is None else now
        while segs:
            data, t0, bt = segs[0]
            if now < t0:
                return
            if bt == 0.0:
                n = len(data)
            else:
                n = min(len(data), int((now - t0) / bt) + 1)
            self.arrived += data[:n]
            if n == len(data):
                segs.popleft()
            else:
                segs[0] = [data[n:], t0 + n * bt, bt]
                return

    def available(self) -> int:
        self._flush()
        return len(self.arrived)

    def take(self, size: int = -1) -> bytes:
        self._flush()
        if size < 0 or size >= len(self.arrived):
            out = bytes(self.arrived)
            self.arrived.clear()
        else:
            out = bytes(self.arrived[:size])
            del self.arrived[:size]
        return out

    def next_arrival(self) -> float | None:
        if self.arrived:
            return self.clock()
        return self.segments[0][1] if self.segments else None

    def next_complete(self) -> float | None:
        """When the oldest reply still on the wire will have arrived whole (None when nothing is on the way)."""
        if self.arrived:
            return self.clock()
        if not self.segments:
            return None
        data, t0, bt = self.segments[0]
        return t0 + (len(data) - 1) * bt

    def discard_arrived(self) -> None:
        self._flush()
        self.arrived.clear()
