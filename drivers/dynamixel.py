"""Dynamixel buses on ``dynamixel_sdk``: Protocol 2.0 (X series: XL330, XL430, XM430, XM540) and 1.0 (AX-12A)."""
from __future__ import annotations

from typing import Sequence

import dynamixel_sdk as dxl
import numpy as np

from .codec import dynamixel1 as dx1
from .codec import dynamixel2 as dx2
from .errors import NoReply, ServoError
from .models import Reg
from .sdkbus import SdkBus
from .values import decode

# Protocol 2.0 status error numbers (low 7 bits of the error byte); bit 7 is the hardware alert.
P2_ERRORS = {1: "result fail", 2: "instruction error", 3: "CRC error", 4: "data range error (value outside what "
             "the register accepts)", 5: "data length error", 6: "data limit error (value outside the servo's limits, "
             "e.g. a goal beyond Min/Max_Position_Limit)", 7: "access error"}
# Protocol 1.0 error bits that mean the instruction was refused; the others are alarms about the servo's state.
P1_REFUSALS = {0x40: "instruction error", 0x10: "checksum error", 0x08: "value out of range",
               0x02: "goal outside CW/CCW_Angle_Limit"}
P1_ALARMS = 0x01 | 0x04 | 0x20  # input voltage, overheating, overload


class Dynamixel2Bus(SdkBus):
    """Protocol 2.0: ping, read, write, sync read, sync write, bulk read, torque on/off."""

    protocol = "dynamixel2"
    sdk = dxl
    pkt_id, pkt_error, pkt_data = 4, 8, 9
    status_size = 11
    codec = dx2

    group_frame = "dynamixel2"
    TX_MAX = 1024   # dynamixel_sdk's Protocol 2.0 TXPACKET_MAX_LEN

    def packet_handler(self):
        dx2.warm()   # the group frames' CRCs: built now, not inside the first reply's deadline
        return dxl.PacketHandler(2.0)

    def rx_packet(self, port):
        return self.ph.rxPacket(port, False)

    def reply_size(self, pkt) -> int:
        # the SDK unstuffs a packet in place and rewrites LEN, leaving the list its stuffed length
        return (pkt[5] | pkt[6] << 8) - 4

    def sync_read_tx(self, ids, addr, size) -> int:
        return self.ph.syncReadTx(self.h, addr, size, list(ids), len(ids), False)

    def status(self, id, error, what, write_addr=None):
        if error & 0x80:  # the servo latched a hardware error (Hardware_Error_Status says which); torque drops
            self.alarms[id] = error & 0x80
        else:
            self.alarms.pop(id, None)
        code = error & 0x7F
        if not code:
            return
        text = P2_ERRORS.get(code, f"error {code}")
        if code == 7 and write_addr is not None and write_addr < self.family.eeprom_end:
            text += (f": {self.name_at(write_addr)} is in EEPROM, writable only with torque off "
                     f"(write Torque_Enable 0 to ID {id} first)")
        raise ServoError(f"ID {id} refused the {what} on {self.port}: {text}", id, code)

    def scan(self, ids=range(0, 253)) -> list[dict]:
        """One broadcast ping finds who is there (~0.8 s, where pinging 253 IDs one by one waits out ~230 timeouts);
        each one found is then pinged alone, which is what tells two servos on one ID apart. A garbled broadcast
        (or nothing at all) falls back to pinging every ID."""
        ids = [int(i) for i in ids]
        if len(ids) <= 16:
            return super().scan(ids)
        with self._txn():
            found, result = self.ph.broadcastPing(self.h)
        if result != dxl.COMM_SUCCESS or not found:
            return super().scan(ids)
        return super().scan([i for i in ids if i in found])

    def bulk_read(self, items: Sequence[tuple[int, str | Reg]]) -> list[int]:
        """One Bulk Read (0x92) for a different register per servo."""
        regs = [(int(i), *self.reg(r)) for i, r in items]
        ids = self._ids([i for i, _, _ in regs])
        param = []
        for i, _, r in regs:
            param += [i, r.addr & 0xFF, r.addr >> 8, r.size & 0xFF, r.size >> 8]
        with self._txn():
            self.flush_input([(i, r.size) for i, _, r in regs])
            result = self.ph.bulkReadTx(self.h, param, len(param), False)
            if result != dxl.COMM_SUCCESS:
                raise self.comm_fail(result, ids[0], "bulk read")
            got = self.collect(ids, {i: r.size for i, _, r in regs})
        missing = [i for i in ids if i not in got]
        if missing:
            self.assemble(ids, got, 0, "bulk read")  # raises NoReply naming them
        return [int(decode(np.frombuffer(got[i], np.uint8), r.size, self._signed(name), self.family.byteorder))
                for i, name, r in regs]


class Dynamixel1Bus(SdkBus):
    """Protocol 1.0 (AX-12A): no Sync Read on the wire, so a group read is one read per servo, silent ones named."""

    protocol = "dynamixel1"
    sdk = dxl
    pkt_id, pkt_error, pkt_data = 2, 4, 5
    codec = dx1

    def packet_handler(self):
        return dxl.PacketHandler(1.0)

    def status(self, id, error, what, write_addr=None):
        alarms = error & P1_ALARMS
        if alarms:
            self.alarms[id] = alarms
        else:
            self.alarms.pop(id, None)
        refused = [t for bit, t in P1_REFUSALS.items() if error & bit]
        if refused:
            raise ServoError(f"ID {id} refused the {what} on {self.port}: {', '.join(refused)}", id, error)

    def sync_read_bytes(self, ids, addr, size) -> np.ndarray:
        got = {}
        for i in ids:
            try:
                got[i] = self.read_bytes(i, addr, size)
            except NoReply:
                continue   # named below, with the others that did not answer
        return self.assemble(ids, got, size, f"group read of {self.name_at(addr)}")
