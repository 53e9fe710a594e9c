"""Feetech STS/SMS and SCS packets: the Dynamixel 1.0 frame (``FF FF ID LEN INST PARAMS CHK``), Feetech instructions.

STS/SMS store multi-byte registers little-endian, SCS big-endian (``byteorder``); the frame itself is the same.
Sync Read (0x82) is answered by one ordinary status packet per listed servo, in the order listed.
"""
from __future__ import annotations

from functools import partial
from typing import Iterable

from . import dynamixel1 as _frame
from .dynamixel1 import BROADCAST_ID, HEADER, Instruction, Status, checksum  # noqa: F401  (re-exported)
from .errors import ProtocolError

PING, READ, WRITE, REG_WRITE, ACTION, SYNC_READ, SYNC_WRITE, RESET = 0x01, 0x02, 0x03, 0x04, 0x05, 0x82, 0x83, 0x06
INSTRUCTIONS = (PING, READ, WRITE, REG_WRITE, ACTION, SYNC_READ, SYNC_WRITE, RESET)
ERR_VOLTAGE, ERR_ANGLE, ERR_OVERHEAT, ERR_CURRENT, ERR_OVERLOAD = 0x01, 0x02, 0x04, 0x08, 0x20
NAME = "Feetech"


def encode_instruction(dev_id: int, instruction: int, params: bytes = b"") -> bytes:
    return _frame.encode_instruction(dev_id, instruction, params, NAME)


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


# the Dynamixel 1.0 builders, with Feetech named in their errors (PING..ACTION and SYNC_WRITE share their codes)
ping, read, write, reg_write, action, sync_write = (
    partial(f, name=NAME) for f in (_frame.ping, _frame.read, _frame.write, _frame.reg_write, _frame.action,
                                     _frame.sync_write))


def sync_read(addr: int, length: int, ids: Iterable[int]) -> bytes:
    return encode_instruction(BROADCAST_ID, SYNC_READ, bytes((addr, length)) + bytes(ids))
