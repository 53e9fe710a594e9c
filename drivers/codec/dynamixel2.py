"""Dynamixel Protocol 2.0 packets: ``FF FF FD 00 | ID | LEN_L LEN_H | INST | PARAMS | CRC_L CRC_H``.

LEN counts the (stuffed) instruction, parameters and CRC. Inside a packet, every ``FF FF FD`` after the length
field gets an extra ``FD`` (byte stuffing) so that the header never appears in the payload; the CRC (poly 0x8005,
the ROBOTIS table) covers the stuffed bytes. Status packets carry INST 0x55 and an error byte before the parameters:
bit 7 "alert" (look at Hardware Error Status), bits 0-6 an error number (:data:`ERR_*`).

A Fast Sync Read / Fast Bulk Read status is one packet from ID 0xFE whose payload is ``ERR ID DATA CRC`` per servo
(the last CRC being the packet's own): :func:`decode_fast_status` splits it. Fast replies are not byte-stuffed:
the ROBOTIS SDK reads them without removing stuffing, so a stuffed one would shift every later servo's data.
"""
from __future__ import annotations

import struct
from typing import Iterable

from .errors import ChecksumError, ProtocolError, TruncatedError
from .packets import Instruction, Status, split_frames  # noqa: F401  (the tuples are part of this API)

HEADER = b"\xff\xff\xfd\x00"
BROADCAST_ID = 0xFE
MAX_ID = 0xFC
STATUS = 0x55
MAX_LENGTH = 8192  # longer than any packet a 253-servo bus needs; a bigger LEN is noise, not a packet

PING, READ, WRITE, REG_WRITE, ACTION, FACTORY_RESET, REBOOT, CLEAR = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x08, 0x10
SYNC_READ, SYNC_WRITE, FAST_SYNC_READ = 0x82, 0x83, 0x8A
BULK_READ, BULK_WRITE, FAST_BULK_READ = 0x92, 0x93, 0x9A
INSTRUCTIONS = (PING, READ, WRITE, REG_WRITE, ACTION, FACTORY_RESET, REBOOT, CLEAR, SYNC_READ, SYNC_WRITE,
                FAST_SYNC_READ, BULK_READ, BULK_WRITE, FAST_BULK_READ)

ERR_RESULT_FAIL, ERR_INSTRUCTION, ERR_CRC, ERR_DATA_RANGE, ERR_DATA_LENGTH, ERR_DATA_LIMIT, ERR_ACCESS = range(1, 8)
ALERT = 0x80


def _make_table() -> tuple[int, ...]:
    table = []
    for i in range(256):
        crc = i << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) if crc & 0x8000 else (crc << 1)
        table.append(crc & 0xFFFF)
    return tuple(table)


CRC_TABLE = _make_table()


_WORD_TABLE: list[int] = []


def _word_table() -> list[int]:
    """CRC of every 2-byte message (init 0): a 16-bit CRC then advances a whole word per lookup."""
    if not _WORD_TABLE:
        import numpy as np
        t = np.array(CRC_TABLE, dtype=np.uint32)
        x = np.arange(65536, dtype=np.uint32)
        c1 = t[x >> 8]
        _WORD_TABLE.extend((((c1 << 8) & 0xFFFF) ^ t[(c1 >> 8) ^ (x & 0xFF)]).tolist())
    return _WORD_TABLE


def warm() -> None:
    """Build the CRC's word table now (~5 ms) rather than inside the first packet's reply deadline."""
    _word_table()


def crc16(data: bytes, crc: int = 0) -> int:
    """The ROBOTIS CRC-16 of ``data`` (continuing from ``crc``).

    Two bytes per step: for a 16-bit CRC, feeding the word ``w`` gives ``T16[crc ^ w]``; a packet of a sync
    read or write is checked in a third of the time of the byte-wise loop.
    """
    n = len(data)
    if n < 8:
        t = CRC_TABLE
        for b in data:
            crc = ((crc << 8) ^ t[((crc >> 8) ^ b) & 0xFF]) & 0xFFFF
        return crc
    w = _WORD_TABLE or _word_table()
    half = n >> 1
    for word in struct.unpack_from(f">{half}H", data):
        crc = w[crc ^ word]
    if n & 1:
        crc = ((crc << 8) ^ CRC_TABLE[((crc >> 8) ^ data[-1]) & 0xFF]) & 0xFFFF
    return crc


def stuff(body: bytes) -> bytes:
    """Insert the stuffing ``FD`` after each ``FF FF FD`` (occurrences cannot overlap, so replace is exact)."""
    return body.replace(b"\xff\xff\xfd", b"\xff\xff\xfd\xfd") if b"\xff\xff\xfd" in body else body


def unstuff(body: bytes) -> bytes:
    return body.replace(b"\xff\xff\xfd\xfd", b"\xff\xff\xfd") if b"\xff\xff\xfd" in body else body


def _frame(dxl_id: int, first: int, payload: bytes) -> bytes:
    body = stuff(bytes((first,)) + payload)
    head = HEADER + struct.pack("<BH", dxl_id, len(body) + 2)
    crc = crc16(body, crc16(head))
    return head + body + struct.pack("<H", crc)


def encode_instruction(dxl_id: int, instruction: int, params: bytes = b"") -> bytes:
    """One instruction packet (bytes on the wire, stuffed, with CRC)."""
    if not 0 <= dxl_id <= BROADCAST_ID:
        raise ProtocolError(f"Dynamixel 2.0 ID must be 0..254, got {dxl_id}")
    return _frame(dxl_id, instruction, bytes(params))


def encode_status(dxl_id: int, error: int = 0, params: bytes = b"") -> bytes:
    """One status packet: INST 0x55, the error byte, then ``params``."""
    if not 0 <= dxl_id <= BROADCAST_ID:
        raise ProtocolError(f"Dynamixel 2.0 ID must be 0..254, got {dxl_id}")
    return _frame(dxl_id, STATUS, bytes((error & 0xFF,)) + bytes(params))


def frame_length(buf: bytes, start: int = 0) -> int | None:
    """Total length of the packet whose header starts at ``buf[start]``, or None while the length bytes are missing."""
    if len(buf) - start < 7:
        return None
    length = buf[start + 5] | (buf[start + 6] << 8)
    if length < 3 or length > MAX_LENGTH:
        raise ProtocolError(f"Dynamixel 2.0 length field {length} is out of range")
    return length + 7


def _check(frame: bytes, stuffed: bool = True) -> tuple[int, bytes]:
    """Validate header, length and CRC; return (id, INST+PARAMS, unstuffed unless ``stuffed`` is False)."""
    frame = bytes(frame)
    if frame[:4] != HEADER:
        raise ProtocolError(f"not a Dynamixel 2.0 packet: starts {frame[:4].hex(' ') or 'empty'}")
    n = frame_length(frame)
    if n is None or len(frame) < n:
        raise TruncatedError(f"Dynamixel 2.0 packet truncated: {len(frame)} bytes, length field wants {n or '>= 7'}")
    if len(frame) > n:
        raise ProtocolError(f"Dynamixel 2.0 packet has {len(frame) - n} bytes after its CRC")
    want = frame[-2] | (frame[-1] << 8)
    got = crc16(frame[:-2])
    if want != got:
        raise ChecksumError(f"Dynamixel 2.0 CRC mismatch: packet says {want:04X}, bytes give {got:04X}")
    if frame[4] > BROADCAST_ID:
        raise ProtocolError(f"Dynamixel 2.0 ID {frame[4]} is out of range")
    return frame[4], unstuff(frame[7:-2]) if stuffed else frame[7:-2]


def decode_instruction(frame: bytes) -> Instruction:
    """One whole instruction packet -> Instruction; raises ProtocolError on anything else."""
    dxl_id, body = _check(frame)
    if body[0] == STATUS:
        raise ProtocolError("expected an instruction packet, got a status packet (INST 0x55)")
    return Instruction(dxl_id, body[0], body[1:])


def decode_status(frame: bytes) -> Status:
    """One whole status packet -> Status; raises ProtocolError on anything else."""
    dxl_id, body = _check(frame)
    if body[0] != STATUS:
        raise ProtocolError(f"expected a status packet (INST 0x55), got INST 0x{body[0]:02X}")
    if len(body) < 2:
        raise ProtocolError("Dynamixel 2.0 status packet has no error byte")
    return Status(dxl_id, body[1], body[2:])


def split(buf: bytes) -> tuple[list[bytes], int, int]:
    """Cut a byte stream into whole packets: ``(frames, consumed, skipped)`` (see :func:`.packets.split_frames`)."""
    return split_frames(buf, HEADER, frame_length, lambda f: crc16(f[:-2]) == (f[-2] | (f[-1] << 8)))


def decode_fast_status(frame: bytes, lengths: Iterable[int]) -> list[Status]:
    """A Fast Sync/Bulk Read reply -> one Status per servo; ``lengths`` are the data bytes asked of each, in order."""
    dxl_id, body = _check(frame, stuffed=False)
    if body[0] != STATUS or dxl_id != BROADCAST_ID:
        raise ProtocolError("not a fast-read status packet (needs ID 0xFE and INST 0x55)")
    out, i = [], 1
    for n in lengths:
        if i + 2 + n > len(body):
            raise TruncatedError(f"fast-read reply ends before servo {len(out) + 1}'s {n} data bytes")
        out.append(Status(body[i + 1], body[i], body[i + 2:i + 2 + n]))
        i += n + 4
    if i != len(body) + 2:
        raise ProtocolError(f"fast-read reply has {len(body) + 2 - i} bytes more than the lengths asked for")
    return out


def encode_fast_status(items: Iterable[tuple[int, int, bytes]]) -> bytes:
    """``(id, error, data)`` per servo -> one Fast Sync/Bulk Read reply; each inner CRC is the running CRC so far."""
    items = list(items)
    if not items:
        raise ProtocolError("a fast-read reply needs at least one servo")
    head = bytearray(HEADER + bytes((BROADCAST_ID, 0, 0, STATUS)))
    payload = bytearray()
    for k, (dxl_id, error, data) in enumerate(items):
        payload += bytes((error & 0xFF, dxl_id)) + bytes(data)
        if k < len(items) - 1:
            payload += b"\x00\x00"  # placeholder, filled with the running CRC below
    body = bytes(payload)
    length = len(body) + 3
    head[5:7] = struct.pack("<H", length)
    # Inner CRCs: the CRC of every byte before them, as the servos compute it while the packet passes down the chain.
    out = bytearray(head)
    i = 0
    for k, (dxl_id, error, data) in enumerate(items):
        seg = 2 + len(data)
        out += body[i:i + seg]
        i += seg
        if k < len(items) - 1:
            out += struct.pack("<H", crc16(out))
            i += 2
    out += struct.pack("<H", crc16(out))
    return bytes(out)


# --- instruction builders (parameters little-endian, as the protocol defines) -------------------------------------
def ping(dxl_id: int) -> bytes:
    return encode_instruction(dxl_id, PING)


def read(dxl_id: int, addr: int, length: int) -> bytes:
    return encode_instruction(dxl_id, READ, struct.pack("<HH", addr, length))


def write(dxl_id: int, addr: int, data: bytes) -> bytes:
    return encode_instruction(dxl_id, WRITE, struct.pack("<H", addr) + bytes(data))


def reg_write(dxl_id: int, addr: int, data: bytes) -> bytes:
    return encode_instruction(dxl_id, REG_WRITE, struct.pack("<H", addr) + bytes(data))


def action(dxl_id: int = BROADCAST_ID) -> bytes:
    return encode_instruction(dxl_id, ACTION)


def reboot(dxl_id: int) -> bytes:
    return encode_instruction(dxl_id, REBOOT)


def factory_reset(dxl_id: int, option: int = 0x02) -> bytes:
    return encode_instruction(dxl_id, FACTORY_RESET, bytes((option,)))


def sync_read(addr: int, length: int, ids: Iterable[int], fast: bool = False) -> bytes:
    return encode_instruction(BROADCAST_ID, FAST_SYNC_READ if fast else SYNC_READ,
                              struct.pack("<HH", addr, length) + bytes(ids))


def sync_write(addr: int, length: int, data: dict[int, bytes]) -> bytes:
    params = bytearray(struct.pack("<HH", addr, length))
    for dxl_id, d in data.items():
        if len(d) != length:
            raise ProtocolError(f"sync write to ID {dxl_id}: {len(d)} data bytes, the packet says {length}")
        params.append(dxl_id)
        params += d
    return encode_instruction(BROADCAST_ID, SYNC_WRITE, bytes(params))


def bulk_read(items: Iterable[tuple[int, int, int]], fast: bool = False) -> bytes:
    """``(id, addr, length)`` per servo."""
    params = b"".join(struct.pack("<BHH", i, a, n) for i, a, n in items)
    return encode_instruction(BROADCAST_ID, FAST_BULK_READ if fast else BULK_READ, params)


def bulk_write(items: Iterable[tuple[int, int, bytes]]) -> bytes:
    """``(id, addr, data)`` per servo."""
    params = b"".join(struct.pack("<BHH", i, a, len(d)) + bytes(d) for i, a, d in items)
    return encode_instruction(BROADCAST_ID, BULK_WRITE, params)
