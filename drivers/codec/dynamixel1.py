"""Dynamixel Protocol 1.0 packets: ``FF FF | ID | LEN | INST | PARAMS | CHK``; Feetech STS/SCS use the same frame.

LEN = params + 2 and CHK = ~(ID + LEN + INST + sum(PARAMS)) & 0xFF. A status packet puts the error byte where the
instruction goes; its bits are the servo's alarms (:data:`drivers.models.AX_HW_ERRORS`), no separate register.
"""
from __future__ import annotations

from typing import Iterable

from .errors import ChecksumError, ProtocolError, TruncatedError
from .packets import Instruction, Status, split_frames  # noqa: F401  (the tuples are part of this API)

HEADER = b"\xff\xff"
BROADCAST_ID = 0xFE
PING, READ, WRITE, REG_WRITE, ACTION, RESET, REBOOT = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x08
SYNC_WRITE, BULK_READ = 0x83, 0x92
INSTRUCTIONS = (PING, READ, WRITE, REG_WRITE, ACTION, RESET, REBOOT, SYNC_WRITE, BULK_READ)
ERR_VOLTAGE, ERR_ANGLE, ERR_OVERHEAT, ERR_RANGE, ERR_CHECKSUM, ERR_OVERLOAD, ERR_INSTRUCTION = (
    0x01, 0x02, 0x04, 0x08, 0x10, 0x20, 0x40)
NAME = "Dynamixel 1.0"


def checksum(body: bytes) -> int:
    """~(sum of ID..last param) & 0xFF."""
    return ~sum(body) & 0xFF


def _frame(dev_id: int, first: int, params: bytes, name: str = NAME) -> bytes:
    if not 0 <= dev_id <= BROADCAST_ID:
        raise ProtocolError(f"{name} ID must be 0..254, got {dev_id}")
    if len(params) > 253:
        raise ProtocolError(f"{name} packet too long: {len(params)} parameter bytes (at most 253)")
    body = bytes((dev_id, len(params) + 2, first)) + bytes(params)
    return HEADER + body + bytes((checksum(body),))


def encode_instruction(dev_id: int, instruction: int, params: bytes = b"", name: str = NAME) -> bytes:
    return _frame(dev_id, instruction, bytes(params), name)


def encode_status(dev_id: int, error: int = 0, params: bytes = b"") -> bytes:
    return _frame(dev_id, error & 0xFF, bytes(params))


def frame_length(buf: bytes, start: int = 0, name: str = NAME) -> int | None:
    """Total length of the packet whose header starts at ``buf[start]``, or None while its LEN byte is missing."""
    if len(buf) - start < 4:
        return None
    if buf[start + 2] == 0xFF:
        raise ProtocolError(f"{name} ID 0xFF is not valid (noise before a header)")
    if buf[start + 3] < 2:
        raise ProtocolError(f"{name} length field {buf[start + 3]} is below 2")
    return buf[start + 3] + 4


def check(frame: bytes, name: str = NAME) -> tuple[int, int, bytes]:
    """Validate one whole packet; return (id, INST-or-error byte, params)."""
    frame = bytes(frame)
    if frame[:2] != HEADER:
        raise ProtocolError(f"not a {name} packet: starts {frame[:2].hex(' ') or 'empty'}")
    n = frame_length(frame, 0, name)
    if n is None or len(frame) < n:
        raise TruncatedError(f"{name} packet truncated: {len(frame)} bytes, length field wants {n or '>= 4'}")
    if len(frame) > n:
        raise ProtocolError(f"{name} packet has {len(frame) - n} bytes after its checksum")
    want, got = frame[-1], checksum(frame[2:-1])
    if want != got:
        raise ChecksumError(f"{name} checksum mismatch: packet says {want:02X}, bytes give {got:02X}")
    return frame[2], frame[4], frame[5:-1]


def decode_instruction(frame: bytes) -> Instruction:
    return Instruction(*check(frame))


def decode_status(frame: bytes) -> Status:
    dev_id, err, params = check(frame)
    if dev_id == BROADCAST_ID:
        raise ProtocolError(f"{NAME} status packet from the broadcast ID")
    return Status(dev_id, err, params)


def split(buf: bytes, name: str = NAME) -> tuple[list[bytes], int, int]:
    """Cut a byte stream into whole packets: ``(frames, consumed, skipped)`` (see :func:`.packets.split_frames`)."""
    return split_frames(buf, HEADER, lambda b, start: frame_length(b, start, name),
                        lambda f: checksum(f[2:-1]) == f[-1])


# The instruction builders below serve Feetech too (same frame, same codes for these); ``name`` is the protocol
# its errors name.

def ping(dev_id: int, name: str = NAME) -> bytes:
    return encode_instruction(dev_id, PING, b"", name)


def read(dev_id: int, addr: int, length: int, name: str = NAME) -> bytes:
    return encode_instruction(dev_id, READ, bytes((addr, length)), name)


def write(dev_id: int, addr: int, data: bytes, name: str = NAME) -> bytes:
    return encode_instruction(dev_id, WRITE, bytes((addr,)) + bytes(data), name)


def reg_write(dev_id: int, addr: int, data: bytes, name: str = NAME) -> bytes:
    return encode_instruction(dev_id, REG_WRITE, bytes((addr,)) + bytes(data), name)


def action(dev_id: int = BROADCAST_ID, name: str = NAME) -> bytes:
    return encode_instruction(dev_id, ACTION, b"", name)


def sync_write(addr: int, length: int, data: dict[int, bytes], name: str = NAME) -> bytes:
    params = bytearray((addr, length))
    for dev_id, d in data.items():
        if len(d) != length:
            raise ProtocolError(f"sync write to ID {dev_id}: {len(d)} data bytes, the packet says {length}")
        params.append(dev_id)
        params += d
    return encode_instruction(BROADCAST_ID, SYNC_WRITE, bytes(params), name)


def bulk_read(items: Iterable[tuple[int, int, int]]) -> bytes:
    """``(id, addr, length)`` per servo (MX/EX series; the AX answers it with an instruction error)."""
    params = bytearray((0x00,))
    for dev_id, addr, length in items:
        params += bytes((length, dev_id, addr))
    return encode_instruction(BROADCAST_ID, BULK_READ, bytes(params))
