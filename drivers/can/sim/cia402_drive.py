"""A simulated CiA 402 position drive on canopen's :class:`~canopen.LocalNode`, with the power state machine enforced.

The drive answers SDO, takes its RPDO1 (as mapped by the master) on SYNC, sends TPDO1 on SYNC, produces heartbeats
when 0x1017 is written, and sends an emergency when it faults. Nothing moves unless the state is Operation Enabled:
in profile position mode the shaft travels to a new set-point at the profile velocity; in cyclic synchronous
position mode it follows the target of each SYNC, at most ``max_velocity`` fast (an ideal position loop).
Positions are in encoder counts, as on the wire; time runs on the injected clock.
"""
from __future__ import annotations

import math
import struct
import time

import canopen

from .. import cia402_od as ob
from ..cia402_states import FAULT_RESET, NEW_SET_POINT, STATUS_BITS, TRANSITIONS, command_of, statusword_of
from ..transport import open_can

FORMATS = {8: "b", 16: "h", 32: "i"}     # PDO entries, little-endian; statusword/controlword read unsigned
UNSIGNED = {ob.CONTROLWORD, ob.STATUSWORD}


class SimCia402Drive:
    def __init__(self, node_id: int, *, interface: str = "virtual", channel=None, network: canopen.Network | None
                 = None, clock=time.monotonic, max_velocity: float = 200_000.0, position: int = 0):
        self.id = node_id
        self.clock = clock
        self.max_velocity = float(max_velocity)      # counts/s
        self.node = canopen.LocalNode(node_id, ob.cia402_dictionary(node_id))
        self._own = network is None
        self.network = network or canopen.Network(open_can(interface, channel)).connect()
        self.network.add_node(self.node)
        self.state = "SWITCH ON DISABLED"             # after its own initialisation, as drives come up
        self.mode = 0
        self.controlword = 0
        self.position = float(position)
        self.velocity = 0.0
        self.target = float(position)
        self.pp_target: float | None = None
        self.error_code = 0
        self.silent = False
        self._pending: dict | None = None
        self.last = clock()
        self.node.add_read_callback(self._on_read)
        self.node.add_write_callback(self._on_write)
        self.network.subscribe(0x80, self._on_sync)
        self._rpdo_cob = None
        self._subscribe_rpdo()
        self.node.nmt.state = "PRE-OPERATIONAL"

    # -- object dictionary
    def _on_read(self, index, subindex, od):
        self.step()
        return {ob.STATUSWORD: self.statusword(), ob.MODE_DISPLAY: self.mode, ob.POSITION_ACTUAL: round(self.position),
                ob.VELOCITY_ACTUAL: round(self.velocity), ob.ERROR_CODE: self.error_code,
                ob.ERROR_REGISTER: 1 if self.error_code else 0}.get(index)

    def _on_write(self, index, subindex, od, data):
        value = od.decode_raw(data)
        if index == ob.CONTROLWORD:
            self.control(value)
        elif index == ob.MODE:
            self.mode = value
        elif index == ob.TARGET_POSITION:
            self.target = float(value)
        elif index == ob.RPDO1_COM and subindex == 1:
            self._subscribe_rpdo(value)

    def _get(self, index, sub=0) -> int:
        obj = self.node.object_dictionary[index]
        var = obj if isinstance(obj, canopen.objectdictionary.ODVariable) else obj[sub]
        return var.decode_raw(self.node.get_data(index, sub))

    def _mapping(self, map_index) -> list[tuple[int, int]]:
        n = self._get(map_index, 0)
        entries = [self._get(map_index, k) for k in range(1, n + 1)]
        return [(e >> 16, e & 0xFF) for e in entries if e]

    def _subscribe_rpdo(self, cob=None) -> None:
        cob = self._get(ob.RPDO1_COM, 1) if cob is None else cob
        if self._rpdo_cob is not None:
            self.network.unsubscribe(self._rpdo_cob, self._on_rpdo)
            self._rpdo_cob = None
        if not cob & 0x80000000:                    # bit 31: PDO not valid
            self._rpdo_cob = cob & 0x7FF
            self.network.subscribe(self._rpdo_cob, self._on_rpdo)

    # -- the state machine
    def statusword(self) -> int:
        word = statusword_of(self.state) | (1 << 9)          # bit 9: remote (controlled over the bus)
        goal = self.pp_target if self.pp_target is not None else self.target
        if abs(goal - self.position) < 1.0:
            word |= STATUS_BITS["target_reached"]
        if self.controlword & NEW_SET_POINT:
            word |= STATUS_BITS["set_point_ack"]
        return word

    def control(self, word: int) -> None:
        rising = word & ~self.controlword
        self.controlword = word
        if self.state == "FAULT":
            if rising & FAULT_RESET:
                self.state, self.error_code = "SWITCH ON DISABLED", 0
                self.node.emcy.reset()
            return
        cmd = command_of(word, self.state)
        if cmd is not None:
            self.state = TRANSITIONS[(self.state, cmd)]
            if self.state == "OPERATION ENABLED":
                self.target = self.position            # enabling never jumps to a stale target
                self.pp_target = None
        if self.state == "OPERATION ENABLED" and self.mode == ob.MODES["profile_position"] and rising & NEW_SET_POINT:
            self.pp_target = self.target

    def trip(self, code: int = 0x2310, register: int = 0x02) -> None:
        """Fault (default: over-current, 0x2310): the drive drops to Fault and sends an emergency."""
        self.state, self.error_code, self.velocity = "FAULT", code, 0.0
        self.node.emcy.send(code, register)

    def silence(self) -> None:
        """The drive loses power: no heartbeat, no PDOs."""
        self.silent = True
        self.node.nmt.stop_heartbeat()

    # -- PDOs and SYNC
    def _on_rpdo(self, can_id, data, timestamp):
        if self.silent or self.node.nmt.state != "OPERATIONAL":
            return
        values, offset = {}, 0
        for index, bits in self._mapping(ob.RPDO1_MAP):
            fmt = FORMATS[bits].upper() if index in UNSIGNED else FORMATS[bits]
            values[index] = struct.unpack_from("<" + fmt, data, offset)[0]
            offset += bits // 8
        self._pending = values                       # synchronous RPDO: acted on at the next SYNC

    def _on_sync(self, can_id, data, timestamp):
        if self.silent:
            return
        self.step()
        if self._pending is not None:
            values, self._pending = self._pending, None
            if ob.TARGET_POSITION in values:
                self.target = float(values[ob.TARGET_POSITION])
            if ob.CONTROLWORD in values:
                self.control(values[ob.CONTROLWORD])
        if self.node.nmt.state != "OPERATIONAL" or self._get(ob.TPDO1_COM, 1) & 0x80000000:
            return
        payload = b""
        for index, bits in self._mapping(ob.TPDO1_MAP):
            fmt = FORMATS[bits].upper() if index in UNSIGNED else FORMATS[bits]
            payload += struct.pack("<" + fmt, self._on_read(index, 0, None))
        self.network.send_message(self._get(ob.TPDO1_COM, 1) & 0x7FF, payload)

    # -- motion
    def step(self, now: float | None = None) -> None:
        now = self.clock() if now is None else now
        dt, self.last = now - self.last, now
        if dt <= 0:
            return
        if self.state != "OPERATION ENABLED":
            self.velocity = 0.0
            return
        if self.mode == ob.MODES["profile_position"]:
            if self.pp_target is None:
                self.velocity = 0.0
                return
            goal = self.pp_target
            vmax = min(self._get(ob.PROFILE_VELOCITY) or self.max_velocity, self.max_velocity)
        elif self.mode == ob.MODES["cyclic_synchronous_position"]:
            goal, vmax = self.target, self.max_velocity
        else:
            return
        err = goal - self.position
        move = math.copysign(min(abs(err), vmax * dt), err)
        self.position += move
        self.velocity = move / dt

    def close(self) -> None:
        self.node.nmt.stop_heartbeat()
        self.network.unsubscribe(0x80, self._on_sync)
        if self._own:
            self.network.disconnect()
