"""Dynamixel buses on ``dynamixel_sdk``: Protocol 2.0 (X series: XL330, XL430, XM430, XM540) and 1.0 (AX-12A)."""
from __future__ import annotations

from typing import Sequence

import dynamixel_sdk as dxl
import numpy as np

from .bus import Reg, ServoError, decode
from .sdkbus import SdkBus

HEADER2 = np.array([0xFF, 0xFF, 0xFD, 0x00], np.uint8)


def _crc_table() -> np.ndarray:
    t = np.zeros(256, np.uint32)
    for i in range(256):
        c = i << 8
        for _ in range(8):
            c = ((c << 1) ^ 0x8005) if c & 0x8000 else c << 1
        t[i] = c & 0xFFFF
    return t


_CRC_TABLE = _crc_table()
_CRC_MATRICES: dict[int, np.ndarray] = {}


def crc16_rows(rows: np.ndarray) -> np.ndarray:
    """ROBOTIS CRC-16 (poly 0x8005, init 0, no reflection) of each row of an (N, L) uint8 array, all at once.

    With init 0 and no final xor the CRC is linear over GF(2), so it is one (N, 8L) x (8L, 16) bit product with a
    matrix built once per length from the CRCs of single-bit messages.
    """
    n, length = rows.shape
    m = _CRC_MATRICES.get(length)
    if m is None:
        m = np.zeros((8 * length, 16), np.uint8)
        for bit in range(8 * length):
            msg = np.zeros(length, np.uint8)
            msg[bit // 8] = 0x80 >> (bit % 8)
            c = 0
            for b in msg.tolist():
                c = ((c << 8) ^ int(_CRC_TABLE[((c >> 8) ^ b) & 0xFF])) & 0xFFFF
            m[bit] = [(c >> (15 - k)) & 1 for k in range(16)]
        _CRC_MATRICES[length] = m = m.astype(np.int32)
    bits = np.unpackbits(rows, axis=1).astype(np.int32) @ m & 1
    return (np.packbits(bits.astype(np.uint8), axis=1).astype(np.uint16) @ np.array([256, 1], np.uint16)).astype(
        np.uint16)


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

    def packet_handler(self):
        return dxl.PacketHandler(2.0)

    def rx_packet(self, port):
        return self.ph.rxPacket(port, False)

    def status_len(self, size):
        return 11 + size

    def parse_rows(self, buf, ids, size):
        n, length = len(ids), 11 + size
        if len(buf) != n * length:
            return None
        a = np.frombuffer(buf, np.uint8).reshape(n, length)
        if not (np.array_equal(a[:, :4], np.broadcast_to(HEADER2, (n, 4))) and np.array_equal(a[:, 4], ids)
                and (a[:, 5] == size + 4).all() and not a[:, 6].any() and (a[:, 7] == 0x55).all()):
            return None
        crc = a[:, -2].astype(np.uint16) | (a[:, -1].astype(np.uint16) << 8)
        if not np.array_equal(crc16_rows(a[:, :-2]), crc):
            return None
        self.row_status(ids, a[:, 8], "sync read")
        return a[:, 9:9 + size]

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

    def bulk_read(self, items: Sequence[tuple[int, str | Reg]]) -> list[int]:
        """One Bulk Read (0x92) for a different register per servo."""
        regs = [(int(i), *self.reg(r)) for i, r in items]
        ids = self._ids([i for i, _, _ in regs])
        param = []
        for i, _, r in regs:
            param += [i, r.addr & 0xFF, r.addr >> 8, r.size & 0xFF, r.size >> 8]
        with self._txn():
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
            with self._txn():
                data, result, error = self.ph.readTxRx(self.h, int(i), addr, size)
            if result == dxl.COMM_SUCCESS:
                self.status(i, error, f"read of {self.name_at(addr)}")
                got[i] = bytes(data)
        return self.assemble(ids, got, size, f"group read of {self.name_at(addr)}")
