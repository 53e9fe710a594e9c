"""A bus of MIT-mode motors over any python-can bus: motor mode on and off, zero, commands, decoded replies.

Every frame to a motor is answered by one reply (on ``id + reply_id_offset``, or on the bus's one shared
``master_id``, where the reply's own ID field tells the motors apart). :meth:`MitBus.command` puts all frames on the
wire first and then collects the replies, so N motors cost one round of N frames each way, not N round trips.
Values outside a motor's ranges are clamped before packing and the clamps are kept in :attr:`MitBus.clamped`.
"""
from __future__ import annotations

import logging
import time

import can

from .errors import CanError
from .mit import Command, Reply, clamp_command, pack_command, unpack_reply
from .transport import open_can
from .vendors import CLEAR, ENTER, EXIT, REPLY_LAYOUTS, ZERO, Vendor, vendor as vendor_row

log = logging.getLogger(__name__)


class MitBus:
    """``motors``: {CAN id: vendor row or name}. ``timeout``: seconds to wait for a round of replies."""

    def __init__(self, motors: dict, *, interface: str = "virtual", channel=None, bitrate: int = 1_000_000,
                 master_id: int | None = None, reply_id_offset: int | None = None, timeout: float = 0.02,
                 bus: can.BusABC | None = None):
        self.motors: dict[int, Vendor] = {int(i): (vendor_row(v) if isinstance(v, str) else v)
                                          for i, v in motors.items()}
        if not self.motors:
            raise CanError("a MIT bus needs at least one motor id")
        for i in self.motors:
            if not 0 < i < 0x800:
                raise CanError(f"CAN id {i} is outside 1..0x7FF (standard 11-bit ids)")
        self.master_id = None if master_id is None else int(master_id)
        self.timeout = float(timeout)
        self._offset = reply_id_offset
        self._route = self._routes()
        # with a reply id per motor the arbitration id alone names the motor (the common, fast case)
        self._by_reply = {rid: m for (rid, _), m in self._route.items()} if self.master_id is None else {}
        self.bus = bus if bus is not None else open_can(interface, channel, bitrate)
        self._own_bus = bus is None
        self.clamped: list[str] = []
        self.stats = {"sent": 0, "replies": 0, "missing": 0, "bus_errors": 0, "stray": 0}

    def reply_id(self, motor_id: int) -> int:
        if self.master_id is not None:
            return self.master_id
        off = self.motors[motor_id].reply_id_offset if self._offset is None else int(self._offset)
        return motor_id + off

    def _routes(self) -> dict:
        """(reply arbitration id, id field in the reply) -> motor id; refuses layouts that cannot tell motors apart."""
        route = {}
        for i, v in self.motors.items():
            bits = {n: b for n, _, b in REPLY_LAYOUTS[v.reply]}["id"]
            key = (self.reply_id(i), i & ((1 << bits) - 1))
            if key in route:
                raise CanError(f"motors {route[key]} and {i} would answer on the same reply id {key[0]:#x} with the "
                               f"same id field; give them distinct low bits or use reply ids instead of master_id")
            if key[0] in self.motors:
                raise CanError(f"motor {i} replies on {key[0]:#x}, which is another motor's command id")
            route[key] = i
        return route

    # -- frames
    def _send(self, motor_id: int, data: bytes) -> None:
        try:
            self.bus.send(can.Message(arbitration_id=motor_id, data=data, is_extended_id=False))
        except can.CanError as e:
            raise CanError(f"CAN motor {motor_id}: send failed ({e}); check the cable, termination and bitrate") \
                from None
        self.stats["sent"] += 1

    def _collect(self, want: set[int], timeout: float | None = None) -> dict[int, Reply]:
        """Replies from the motors in ``want`` until all came or the timeout passed (missing ones are absent)."""
        got: dict[int, Reply] = {}
        deadline = time.monotonic() + (self.timeout if timeout is None else timeout)
        while want - got.keys():
            left = deadline - time.monotonic()
            if left <= 0:
                break
            msg = self.bus.recv(left)
            if msg is None:
                break
            if msg.is_error_frame:
                self.stats["bus_errors"] += 1
                continue
            if msg.is_extended_id or len(msg.data) < 8:
                continue
            motor = self._motor_of(msg)
            if motor is None or motor not in want:
                self.stats["stray"] += 1
                continue
            got[motor] = unpack_reply(self.motors[motor], msg.data)
        self.stats["replies"] += len(got)
        self.stats["missing"] += len(want) - len(got)
        return got

    def _motor_of(self, msg: can.Message) -> int | None:
        aid = msg.arbitration_id
        if self.master_id is None:
            return self._by_reply.get(aid)
        for (rid, field), motor in self._route.items():
            if rid == aid:
                layout = REPLY_LAYOUTS[self.motors[motor].reply]
                first, bits = next((f, b) for n, f, b in layout if n == "id")
                value = (int.from_bytes(bytes(msg.data[:8]), "big") >> (64 - first - bits)) & ((1 << bits) - 1)
                if value == field:
                    return motor
        return None

    def _special(self, ids, data: bytes, timeout: float | None = None) -> dict[int, Reply]:
        ids = self._ids(ids)
        for i in ids:
            self._send(i, data)
        return self._collect(set(ids), timeout)

    def _ids(self, ids) -> list[int]:
        ids = list(self.motors) if ids is None else [int(i) for i in ids]
        unknown = [i for i in ids if i not in self.motors]
        if unknown:
            raise CanError(f"CAN motor {unknown[0]} is not on this bus (motors: {sorted(self.motors)})")
        return ids

    # -- what a user does
    def enable(self, ids=None, timeout: float | None = None) -> dict[int, Reply]:
        """Enter motor mode (torque on with zero gains until the first command)."""
        return self._special(ids, ENTER, timeout)

    def disable(self, ids=None, timeout: float | None = None) -> dict[int, Reply]:
        """Exit motor mode: torque off. Also the harmless way to ask a motor for its state."""
        return self._special(ids, EXIT, timeout)

    def set_zero(self, ids=None, timeout: float | None = None) -> dict[int, Reply]:
        """The present position of each motor becomes its zero."""
        return self._special(ids, ZERO, timeout)

    def clear_errors(self, ids=None, timeout: float | None = None) -> dict[int, Reply]:
        """Clear latched errors on motors that understand it (Damiao)."""
        ids = [i for i in self._ids(ids) if self.motors[i].clear_error]
        return self._special(ids, CLEAR, timeout) if ids else {}

    def command(self, commands: dict[int, Command], timeout: float | None = None) -> dict[int, Reply]:
        """Send one MIT command to each motor, then collect their replies. Values outside a motor's ranges are
        clamped first (never wrapped); the clamp lines of this call are in :attr:`clamped`."""
        frames, clamped = [], []
        for i, cmd in commands.items():
            self._ids([i])
            cmd, report = clamp_command(self.motors[i], cmd)
            clamped += [f"motor {i}: {line}" for line in report]
            frames.append((i, pack_command(self.motors[i], cmd)))
        self.clamped = clamped
        for line in clamped:
            log.warning(line)
        for i, data in frames:
            self._send(i, data)
        return self._collect({i for i, _ in frames}, timeout)

    def drain(self) -> None:
        """Forget frames already waiting (late replies of an earlier round)."""
        while self.bus.recv(0) is not None:
            pass

    def close(self) -> None:
        if self._own_bus:
            self.bus.shutdown()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
