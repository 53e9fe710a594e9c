"""Dynamixel buses on ``dynamixel_sdk``: Protocol 2.0 (X series: XL330, XL430, XM430, XM540) and 1.0 (AX-12A)."""
from __future__ import annotations

from typing import Sequence

import dynamixel_sdk as dxl
import numpy as np

from .bus import Reg, ServoError, decode
from .sdkbus import SdkBus

def _crc_table() -> list[int]:
    t = []
    for i in range(256):
        c = i << 8
        for _ in range(8):
            c = ((c << 1) ^ 0x8005) if c & 0x8000 else c << 1
        t.append(c & 0xFFFF)
    return t


_CRC_TABLE = _crc_table()
_CRC_BY_POSITION: dict[int, np.ndarray] = {}


def _position_tables(length: int) -> np.ndarray:
    """(length, 256) uint16: the CRC of a message that is all zeros except byte value v at position j."""
    t = _CRC_BY_POSITION.get(length)
    if t is None:
        t = np.zeros((length, 256), np.uint16)
        col = list(range(256))  # CRC of the one-byte messages [v] (init 0): the byte goes through the table once
        col = [_CRC_TABLE[v] for v in col]
        t[length - 1] = col
        for j in range(length - 2, -1, -1):  # one more zero byte after it: one more table step
            col = [((c << 8) ^ _CRC_TABLE[(c >> 8) & 0xFF]) & 0xFFFF for c in col]
            t[j] = col
        _CRC_BY_POSITION[length] = t
    return t


_RESIDUE: dict[int, np.ndarray] = {}


def crc_residue_rows(packets: np.ndarray) -> np.ndarray:
    """(N,) uint16, zero where a whole packet (CRC low, high byte last) carries the right CRC: its body's CRC
    xor-ed with the CRC it carries, in one table gather and one reduction."""
    n, length = packets.shape
    t = _RESIDUE.get(length)
    if t is None:
        t = np.zeros((length, 256), np.uint16)
        t[:-2] = _position_tables(length - 2)
        t[-2] = np.arange(256)
        t[-1] = np.arange(256) << 8
        _RESIDUE[length] = t
    return np.bitwise_xor.reduce(t[np.arange(length), packets], axis=1)


def crc16_rows(rows: np.ndarray) -> np.ndarray:
    """ROBOTIS CRC-16 (poly 0x8005, init 0, no reflection) of each row of an (N, L) uint8 array, all at once.

    With init 0 and no final xor the CRC is linear over GF(2): the CRC of a row is the xor of the CRCs of its bytes
    each alone in its place, looked up in a table built once per length.
    """
    n, length = rows.shape
    t = _position_tables(length)
    return np.bitwise_xor.reduce(t[np.arange(length), rows], axis=1)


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
        self._heads: dict = {}
        self._frames: dict = {}  # group request packets by (kind, ids, addr, size): framed once per group
        return dxl.PacketHandler(2.0)

    def rx_packet(self, port):
        return self.ph.rxPacket(port, False)

    def status_len(self, size):
        return 11 + size

    def parse_rows(self, buf, ids, size):
        n, length = len(ids), 11 + size
        if len(buf) != n * length:
            return None
        key = (tuple(ids), size)
        check = self._heads.get(key)
        if check is None:
            # FF FF FD 00 | ID | LEN_L LEN_H | 0x55 is the same every cycle for one group: a template and a mask
            tmpl = np.zeros((n, length), np.uint8)
            tmpl[:, :4] = (0xFF, 0xFF, 0xFD, 0x00)
            tmpl[:, 4], tmpl[:, 5], tmpl[:, 7] = ids, size + 4, 0x55
            mask = np.zeros((n, length), np.uint8)
            mask[:, :8] = 0xFF
            check = (tmpl.ravel(), mask.ravel())
            self._heads = {key: check}
        flat = np.frombuffer(buf, np.uint8)
        if ((flat ^ check[0]) & check[1]).any():
            return None
        a = flat.reshape(n, length)
        if crc_residue_rows(a).any():
            return None
        if a[:, 8].any() or self.alarms:
            self.row_status(ids, a[:, 8], "sync read")
        return a[:, 9:9 + size]

    def sync_read_tx(self, ids, addr, size) -> int:
        """Sync Read (0x82). The request is the same bytes every cycle for one group: framed once, then resent."""
        key = ("r", tuple(ids), addr, size)
        pkt = self._frames.get(key)
        if pkt is None:
            n = len(ids)
            a = np.array([0xFF, 0xFF, 0xFD, 0x00, 0xFE, (n + 7) & 0xFF, (n + 7) >> 8, 0x82, addr & 0xFF, addr >> 8,
                          size & 0xFF, size >> 8, *ids, 0, 0], np.uint8)
            a[-2:] = crc16_rows(a[None, :-2]).astype("<u2").view(np.uint8)
            pkt = a.tobytes()
            if b"\xff\xff\xfd" in pkt[3:]:  # would need byte stuffing: the SDK frames that one
                return self.ph.syncReadTx(self.h, addr, size, list(ids), len(ids), False)
            self._frames = self._frames if len(self._frames) < 64 else {}  # groups come and go; keep a few
            self._frames[key] = pkt
        h = self.h
        h.clearPort()
        if h.writePort(pkt) != len(pkt):
            return dxl.COMM_TX_FAIL
        h.setPacketTimeout((11 + size) * len(ids))  # what the SDK's syncReadTx allows for the replies
        return dxl.COMM_SUCCESS

    def sync_write_bytes(self, ids, addr, data):
        """Sync Write (0x83). The packet is framed here with the table CRC (the SDK's per-byte Python CRC is most of
        a 20-servo cycle's driver time); one that would need byte stuffing goes through the SDK as it is."""
        n, size = data.shape
        plen = 4 + n * (1 + size)
        if 10 + plen > 250:  # over the SDK's TXPACKET_MAX_LEN: let it refuse with its own code
            return super().sync_write_bytes(ids, addr, data)
        key = ("w", tuple(ids), addr, size)
        pkt = self._frames.get(key)
        if pkt is None:  # header, IDs and length stay; each cycle fills in the values and the CRC
            pkt = np.empty(10 + plen, np.uint8)
            pkt[:8] = (0xFF, 0xFF, 0xFD, 0x00, 0xFE, (plen + 3) & 0xFF, (plen + 3) >> 8, 0x83)
            pkt[8:12] = (addr & 0xFF, addr >> 8, size & 0xFF, size >> 8)
            pkt[12:12 + n * (1 + size)].reshape(n, 1 + size)[:, 0] = ids
            self._frames = self._frames if len(self._frames) < 64 else {}
            self._frames[key] = pkt
        pkt[12:12 + n * (1 + size)].reshape(n, 1 + size)[:, 1:] = data
        pkt[-2:] = crc16_rows(pkt[None, :-2]).astype("<u2").view(np.uint8)
        raw = pkt.tobytes()
        if b"\xff\xff\xfd" in raw[3:-2]:
            return super().sync_write_bytes(ids, addr, data)
        with self._txn():
            self.h.clearPort()
            written = self.h.writePort(raw)
        if written != len(raw):
            raise self.comm_fail(dxl.COMM_TX_FAIL, ids[0], f"sync write of {self.name_at(addr)}")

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
