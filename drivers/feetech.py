"""Feetech buses on ``scservo_sdk``: STS/SMS (STS3215, little-endian) and SCS (SCS0009, big-endian).

scservo_sdk keeps the byte order in a module global (``PacketHandler(1)`` flips it for every handler in the
process), so each transaction takes one process-wide lock and sets the order of its own bus first. Register
values are packed and unpacked here, not by the SDK, so the global only matters to the SDK's own ping.
"""
from __future__ import annotations

import scservo_sdk as scs
from scservo_sdk import scservo_def

from .codec import feetech as ft
from .sdkbus import FEETECH_GLOBAL, SdkBus

ALARM_BITS = {0x01: "input voltage", 0x02: "angle", 0x04: "overheating", 0x08: "overcurrent", 0x20: "overload"}


class FeetechBus(SdkBus):
    """STS/SMS: ping, read, write, sync read (0x82), sync write, torque on/off. No bulk read on the wire."""

    protocol = "feetech-sts"
    sdk = scs
    pkt_id, pkt_error, pkt_data = 2, 4, 5
    global_lock = FEETECH_GLOBAL
    end = 0  # scservo_sdk protocol_end: 0 little-endian, 1 big-endian

    group_frame = "feetech"
    codec = ft

    def packet_handler(self):
        with FEETECH_GLOBAL:
            return scs.PacketHandler(self.end)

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
