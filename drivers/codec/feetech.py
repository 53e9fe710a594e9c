"""Feetech STS/SMS and SCS packets: the Dynamixel 1.0 frame (``FF FF ID LEN INST PARAMS CHK``), Feetech instructions.

STS/SMS store multi-byte registers little-endian, SCS big-endian (``byteorder``); the frame itself is the same.
Sync Read (0x82) is answered by one ordinary status packet per listed servo, in the order listed.
"""
from __future__ import annotations

from typing import Iterable

from . import dynamixel1 as _frame
from .dynamixel1 import BROADCAST_ID, HEADER, Instruction, Status, checksum  # noqa: F401  (re-exported)
from .errors import ProtocolError

PING, READ, WRITE, REG_WRITE, ACTION, SYNC_READ, SYNC_WRITE, RESET = 0x01, 0x02, 0x03, 0x04, 0x05, 0x82, 0x83, 0x06
INSTRUCTIONS = (PING, READ, WRITE, REG_WRITE, ACTION, SYNC_READ, SYNC_WRITE, RESET)
ERR_VOLTAGE, ERR_ANGLE, ERR_OVERHEAT, ERR_CURRENT, ERR_OVERLOAD = 0x01, 0x02, 0x04, 0x08, 0x20
NAME = "Feetech"
BYTEORDER = {"feetech-sts": "little", "feetech-scs": "big"}


def encode_instruction(dev_id: int, instruction: int, params: bytes = b"") -> bytes:
    return _frame._frame(dev_id, instruction, bytes(params), NAME)


def encode_status(dev_id: int, error: int = 0, params: bytes = b"") -> bytes:
    return _frame._frame(dev_id, error & 0xFF, bytes(params), NAME)


def frame_length(buf: bytes, start: int = 0) -> int | None:
    return _frame.frame_length(buf, start, NAME)


def decode_instruction(frame: bytes) -> Instruction:
    return Instruction(*_frame.check(frame, NAME))


def decode_status(frame: bytes) -> Status:
    dev_id, err, params = _frame.check(frame, NAME)
    if dev_id == BROADCAST_ID:
        raise ProtocolError(f"{NAME} status packet from the broadcast ID")
    return Status(dev_id, err, params)


def split(buf: bytes) -> tuple[list[bytes], int, int]:
    return _frame.split(buf, NAME)


def word(value: int, byteorder: str = "little") -> bytes:
    """A 16-bit register value in the series' byte order."""
    return (value & 0xFFFF).to_bytes(2, byteorder)


def ping(dev_id: int) -> bytes:
    return encode_instruction(dev_id, PING)


def read(dev_id: int, addr: int, length: int) -> bytes:
    return encode_instruction(dev_id, READ, bytes((addr, length)))


def write(dev_id: int, addr: int, data: bytes) -> bytes:
    return encode_instruction(dev_id, WRITE, bytes((addr,)) + bytes(data))


def reg_write(dev_id: int, addr: int, data: bytes) -> bytes:
    return encode_instruction(dev_id, REG_WRITE, bytes((addr,)) + bytes(data))


def action(dev_id: int = BROADCAST_ID) -> bytes:
    return encode_instruction(dev_id, ACTION)


def sync_read(addr: int, length: int, ids: Iterable[int]) -> bytes:
    return encode_instruction(BROADCAST_ID, SYNC_READ, bytes((addr, length)) + bytes(ids))


def sync_write(addr: int, length: int, data: dict[int, bytes]) -> bytes:
    params = bytearray((addr, length))
    for dev_id, d in data.items():
        if len(d) != length:
            raise ProtocolError(f"sync write to ID {dev_id}: {len(d)} data bytes, the packet says {length}")
        params.append(dev_id)
        params += d
    return encode_instruction(BROADCAST_ID, SYNC_WRITE, bytes(params))
