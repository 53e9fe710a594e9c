"""One group's Sync Read and Sync Write, framed once: what stays the same every cycle of a control loop is built
when the group is first used, so a cycle only fills in values and checks replies.

A control loop sends the same two packets every cycle for one list of IDs and one register each: the Sync Read
request is the same bytes every time, its replies have one known length and a header that only the data, error
byte and checksum vary in, and the Sync Write differs only in its values and checksum. :class:`SyncRead` and
:class:`SyncWrite` hold those parts for Dynamixel 2.0 (CRC-16) and for the 1.0-style frame of Feetech STS/SCS
(one's-complement sum; ``protocol="feetech"``). Byte stuffing (Dynamixel 2.0) is left to the general codec: a request or a
reply that would need it is refused here (``None``) and the caller takes the packet-by-packet path.

    rd = SyncRead("dynamixel2", ids, 132, 4, "<i4")    # Present Position of X-series servos
    port.write(rd.request); values = rd.values(port.read(rd.reply_len))   # (N,) int64, or None: look closer
    port.write(SyncWrite("dynamixel2", ids, 116, 4, "<i").packet([2048] * len(ids)))
"""
from __future__ import annotations

import struct
from functools import reduce
from operator import xor

import numpy as np

from . import dynamixel2 as dx

#: groups up to this many servos are checked and unpacked in Python rather than numpy (see SyncRead.__init__):
#: measured here, with a sleep through the wire time before each check as on a timed bus, Python won up to ~8
#: Dynamixel replies (a CRC is 7 table lookups a reply) and ~12 Feetech ones (a checksum is one sum())
SMALL_GROUP = {"dynamixel2": 8, "feetech": 12}

_CRC_RESIDUE: dict[int, np.ndarray] = {}


def _residue_table(length: int) -> np.ndarray:
    """(length, 256) uint16: what byte value v at position j of a ``length``-byte packet adds to the xor of the CRC
    of its body (all but the last two bytes) with the CRC it carries (low byte, high byte last).

    The ROBOTIS CRC (init 0, no final xor) is linear over GF(2), so a packet is intact exactly when the xor over its
    positions of these entries is zero.
    """
    t = _CRC_RESIDUE.get(length)
    if t is None:
        body = length - 2
        t = np.zeros((length, 256), np.uint16)
        col = np.array(dx.CRC_TABLE, np.uint32)          # CRC of the one-byte message [v]
        tab = col.copy()
        t[body - 1] = col
        for j in range(body - 2, -1, -1):                 # one more zero byte after it: one more table step
            col = ((col << 8) ^ tab[(col >> 8) & 0xFF]) & 0xFFFF
            t[j] = col
        t[-2] = np.arange(256)
        t[-1] = np.arange(256) << 8
        _CRC_RESIDUE[length] = t
    return t


class SyncRead:
    """A Sync Read (0x82) of ``size`` bytes at ``addr`` from ``ids``: the request, and a check of the replies.

    ``dtype`` (a numpy dtype string such as ``"<i4"``, of ``size`` bytes) is how the register's bytes read as a
    number; None leaves the decoding to the caller, which then gets the (N, size) data bytes.
    """

    def __init__(self, protocol: str, ids, addr: int, size: int, dtype: str | None = None):
        self.ids = tuple(int(i) for i in ids)
        n = len(self.ids)
        self.protocol, self.addr, self.size, self.dtype = protocol, int(addr), int(size), dtype
        if protocol == "dynamixel2":
            head = [0xFF, 0xFF, 0xFD, 0x00, 0xFE, (n + 7) & 0xFF, (n + 7) >> 8, 0x82,
                    addr & 0xFF, addr >> 8, size & 0xFF, size >> 8, *self.ids]
            crc = dx.crc16(bytes(head))
            req = bytes(head + [crc & 0xFF, crc >> 8])
            self.request = None if b"\xff\xff\xfd" in req[3:] else req   # would need stuffing
            self.row = row = 11 + size                   # FF FF FD 00 ID LEN_L LEN_H 55 ERR DATA CRC_L CRC_H
            heads = [(0, b"\xff" * n), (1, b"\xff" * n), (2, b"\xfd" * n), (3, b"\x00" * n), (4, bytes(self.ids)),
                     (5, bytes([(size + 4) & 0xFF]) * n), (6, bytes([(size + 4) >> 8]) * n), (7, b"\x55" * n)]
            self.err_at, self.data_at = 8, 9
            # The header's share of the CRC residue is fixed per row; only error, data and CRC positions vary.
            t = _residue_table(row)
            fixed = np.zeros(n, np.uint16)
            for k, want in heads:
                fixed ^= t[k, np.frombuffer(want, np.uint8)]
            self._fixed = fixed.tobytes()
            self._vary = t[8:].reshape(-1).copy()
            self._offsets = (np.arange(row - 8) * 256).astype(np.intp)
            self._fixed_rows = list(zip(range(8, n * row, row), fixed.tolist()))
            self._vary_lists = [t[j].tolist() for j in range(8, row)]
        else:                                            # FF FF ID LEN ERR DATA CHK
            body = [0xFE, n + 4, 0x82, addr, size, *self.ids]
            # LEN is one byte: a longer group cannot be asked for in one packet
            self.request = bytes([0xFF, 0xFF, *body, ~sum(body) & 0xFF]) if n + 4 <= 0xFF else None
            self.row = row = 6 + size
            heads = [(0, b"\xff" * n), (1, b"\xff" * n), (2, bytes(self.ids)), (3, bytes([size + 2]) * n)]
            self.err_at, self.data_at = 4, 5
            # ~(ID + LEN + ERR + DATA) is the checksum, so with FF FF a whole row sums to 0xFD modulo 256
            self._sums = b"\xfd" * n
            self._starts = range(0, n * row, row)
        self.heads = heads
        self.n = n
        # A few rows are cheaper to check and unpack in Python than through numpy's per-call cost (which, on a VM
        # thread just woken from a sleep through the wire time, is several microseconds a call: 7-12 us against
        # 12-16 us for 6 replies in an interleaved test here).
        self._small = n <= SMALL_GROUP.get(protocol, 0)
        code = {"u1": "B", "i1": "b", "u2": "H", "i2": "h", "u4": "I", "i4": "i"}.get((dtype or "")[-2:])
        self._unpack = (struct.Struct((dtype[0] if dtype[0] in "<>" else "<")
                                      + (f"{self.data_at}x{code}{row - self.data_at - size}x") * n).unpack_from
                        if self._small and code else None)
        self.reply_len = n * row
        self.no_errors = bytes(n)

    def values(self, buf: bytes) -> np.ndarray | None:
        """(N,) int64 register values (or (N, size) uint8 data without a dtype) when ``buf`` is exactly N intact
        replies from the group's IDs in order, else None. Error bytes are not looked at: see :meth:`errors`."""
        if len(buf) != self.reply_len:
            return None
        row = self.row
        for k, want in self.heads:
            if buf[k::row] != want:
                return None
        if self.protocol == "dynamixel2" and self._small:
            vary = self._vary_lists
            for k, fixed in self._fixed_rows:
                if reduce(xor, map(list.__getitem__, vary, buf[k:k + row - 8])) != fixed:
                    return None
        elif self.protocol == "dynamixel2":
            a = np.frombuffer(buf, np.uint8).reshape(self.n, row)
            res = np.bitwise_xor.reduce(self._vary[a[:, 8:] + self._offsets], axis=1)
            if res.tobytes() != self._fixed:
                return None
        elif self._small:
            for k in self._starts:   # a few rows: cheaper in Python than numpy's per-call cost
                if sum(buf[k:k + row]) & 0xFF != 0xFD:
                    return None
        elif np.frombuffer(buf, np.uint8).reshape(self.n, row).sum(axis=1, dtype=np.uint8).tobytes() != self._sums:
            return None
        if self.dtype is None:
            return np.frombuffer(buf, np.uint8).reshape(self.n, row)[:, self.data_at:self.data_at + self.size]
        if self._unpack is not None:
            return np.array(self._unpack(buf), np.int64)
        return np.ndarray((self.n,), self.dtype, buf, self.data_at, (row,)).astype(np.int64)

    def errors(self, buf: bytes) -> bytes:
        """The status error byte of each reply in a ``buf`` that :meth:`values` accepted."""
        return buf[self.err_at::self.row]


class SyncWrite:
    """A Sync Write (0x83) of ``size``-byte values at ``addr`` to ``ids``; ``fmt`` packs one value (a :mod:`struct`
    code with its byte order, e.g. ``"<H"``)."""

    @staticmethod
    def packet_length(protocol: str, n: int, size: int) -> int:
        """Bytes on the wire of a Sync Write of ``size`` bytes to ``n`` servos."""
        return (14 if protocol == "dynamixel2" else 8) + n * (1 + size)

    def __init__(self, protocol: str, ids, addr: int, size: int, fmt: str):
        """Raises ValueError for a group too long for one packet (Feetech's LEN is one byte)."""
        self.ids = tuple(int(i) for i in ids)
        n = len(self.ids)
        self.protocol, self.addr, self.size = protocol, int(addr), int(size)
        # One struct call packs every (id, value) pair; the ids sit in the even slots of a reused argument list.
        self._pack = struct.Struct(fmt[0] + ("B" + fmt[1:]) * n).pack
        self._args = [0] * (2 * n)
        self._args[0::2] = self.ids
        plen = 4 + n * (1 + size)
        if protocol == "dynamixel2":
            self.head = bytes([0xFF, 0xFF, 0xFD, 0x00, 0xFE, (plen + 3) & 0xFF, (plen + 3) >> 8, 0x83,
                               addr & 0xFF, addr >> 8, size & 0xFF, size >> 8])
            self._crc = dx.crc16(self.head)
        else:
            self.head = bytes([0xFF, 0xFF, 0xFE, plen, 0x83, addr, size])
            self._sum = sum(self.head[2:])
        self.length = self.packet_length(protocol, n, size)

    def packet(self, values: list[int]) -> bytes | None:
        """The packet for N integer ``values`` that fit the register (the caller checked); None when it would need
        Dynamixel byte stuffing."""
        args = self._args
        args[1::2] = values
        raw = self._pack(*args)
        if self.protocol == "dynamixel2":
            pkt = self.head + raw
            if pkt.find(b"\xff\xff\xfd", 3) >= 0:
                return None
            crc = dx.crc16(raw, self._crc)
            return pkt + bytes((crc & 0xFF, crc >> 8))
        return self.head + raw + bytes((~(self._sum + sum(raw)) & 0xFF,))
