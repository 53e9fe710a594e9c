"""Feetech buses on ``scservo_sdk``: STS/SMS (STS3215, little-endian) and SCS (SCS0009, big-endian).

scservo_sdk keeps the byte order in a module global (``PacketHandler(1)`` flips it for every handler in the
process), so each transaction takes one process-wide lock and sets the order of its own bus first. Register
values are packed and unpacked here, not by the SDK, so the global only matters to the SDK's own ping.
"""
from __future__ import annotations

import numpy as np
import scservo_sdk as scs
from scservo_sdk import scservo_def

from .sdkbus import FEETECH_GLOBAL, SdkBus

ALARM_BITS = {0x01: "input voltage", 0x02: "angle", 0x04: "overheating", 0x08: "overcurrent", 0x20: "overload"}


class FeetechBus(SdkBus):
    """STS/SMS: ping, read, write, sync read (0x82), sync write, torque on/off. No bulk read on the wire."""

    protocol = "feetech-sts"
    sdk = scs
    pkt_id, pkt_error, pkt_data = 2, 4, 5
    global_lock = FEETECH_GLOBAL
    end = 0  # scservo_sdk protocol_end: 0 little-endian, 1 big-endian

    def packet_handler(self):
        self._frames: dict = {}  # group packets by (kind, ids, addr, size)
        self._heads: dict = {}
        with FEETECH_GLOBAL:
            return scs.PacketHandler(self.end)

    def status_len(self, size):
        return 6 + size

    def parse_rows(self, buf, ids, size):
        n, length = len(ids), 6 + size
        if len(buf) != n * length:
            return None
        key = (tuple(ids), size)
        check = self._heads.get(key)
        if check is None:  # FF FF | ID | LEN is the same every cycle for one group: a template and a mask
            tmpl = np.zeros((n, length), np.uint8)
            tmpl[:, :2], tmpl[:, 2], tmpl[:, 3] = 0xFF, ids, size + 2
            mask = np.zeros((n, length), np.uint8)
            mask[:, :4] = 0xFF
            check = (tmpl.ravel(), mask.ravel())
            self._heads = {key: check}
        flat = np.frombuffer(buf, np.uint8)
        if ((flat ^ check[0]) & check[1]).any():
            return None
        a = flat.reshape(n, length)
        # checksum: ~(ID + LEN + ERR + data) & 0xFF, so body + checksum is 255 modulo 256 in every row
        if ((a[:, 2:].sum(axis=1, dtype=np.int64) & 0xFF) != 0xFF).any():
            return None
        if a[:, 4].any() or self.alarms:
            self.row_status(ids, a[:, 4], "sync read")
        return a[:, 5:5 + size]

    def sync_read_tx(self, ids, addr, size) -> int:
        """Sync Read (0x82): the same request bytes every cycle for one group, framed once."""
        key = ("r", tuple(ids), addr, size)
        pkt = self._frames.get(key)
        if pkt is None:
            body = [0xFE, len(ids) + 4, 0x82, addr, size, *ids]
            pkt = bytes([0xFF, 0xFF, *body, ~sum(body) & 0xFF])
            self._frames = self._frames if len(self._frames) < 64 else {}
            self._frames[key] = pkt
        h = self.h
        h.clearPort()
        if h.writePort(pkt) != len(pkt):
            return scs.COMM_TX_FAIL
        h.setPacketTimeout((6 + size) * len(ids))  # what the SDK's syncReadTx allows for the replies
        return scs.COMM_SUCCESS

    def sync_write_bytes(self, ids, addr, data):
        """Sync Write (0x83), framed here: header and IDs once per group, values and checksum each cycle."""
        n, size = data.shape
        length = n * (1 + size) + 4
        if length + 4 > 250:  # over the SDK's TXPACKET_MAX_LEN: let it refuse with its own code
            return super().sync_write_bytes(ids, addr, data)
        key = ("w", tuple(ids), addr, size)
        pkt = self._frames.get(key)
        if pkt is None:
            pkt = np.empty(length + 4, np.uint8)
            pkt[:7] = (0xFF, 0xFF, 0xFE, length, 0x83, addr, size)
            pkt[7:-1].reshape(n, 1 + size)[:, 0] = ids
            self._frames = self._frames if len(self._frames) < 64 else {}
            self._frames[key] = pkt
        pkt[7:-1].reshape(n, 1 + size)[:, 1:] = data
        pkt[-1] = ~int(pkt[2:-1].sum(dtype=np.int64)) & 0xFF
        raw = pkt.tobytes()
        with self._txn():
            self.h.clearPort()
            written = self.h.writePort(raw)
        if written != len(raw):
            raise self.comm_fail(scs.COMM_TX_FAIL, ids[0], f"sync write of {self.name_at(addr)}")

    def before_transaction(self):
        scservo_def.SCS_SETEND(self.end)

    def status(self, id, error, what, write_addr=None):
        # Feetech status bytes only report conditions (they never say "refused"); keep them for the caller.
        if error:
            self.alarms[id] = error
        else:
            self.alarms.pop(id, None)

    def write_bytes(self, id, addr, data):
        lock = self.family.table.get("Lock")
        if lock is not None and addr < self.family.eeprom_end and addr != lock.addr:
            # EEPROM keeps a write across power cycles only while Lock is 0; lock it again afterwards.
            with self.lock:
                super().write_bytes(id, lock.addr, b"\x00")
                try:
                    super().write_bytes(id, addr, data)
                finally:
                    super().write_bytes(id, lock.addr, b"\x01")
            return
        super().write_bytes(id, addr, data)


class ScsBus(FeetechBus):
    """SCS series (SCS0009): the same packets, big-endian registers."""

    protocol = "feetech-scs"
    end = 1
