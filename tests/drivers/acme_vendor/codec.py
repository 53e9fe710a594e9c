"""Acme packets: Acme licensed the 1.0-style frame (``FF FF ID LEN INST PARAMS CHK``) and numbered its own five
instructions; a status packet's error byte carries the servo's alarm bits."""
from __future__ import annotations

from drivers.codec import dynamixel1 as _frame
from drivers.codec.packets import Status

NAME = "Acme"
BROADCAST_ID = _frame.BROADCAST_ID
PING, READ, WRITE, SYNC_READ, SYNC_WRITE = 0x01, 0x02, 0x03, 0x82, 0x83


def encode_instruction(dev_id: int, instruction: int, params: bytes = b"") -> bytes:
    return _frame.encode_instruction(dev_id, instruction, params, NAME)


def encode_status(dev_id: int, error: int = 0, params: bytes = b"") -> bytes:
    return _frame.encode_status(dev_id, error, params)


def decode_status(frame: bytes) -> Status:
    return Status(*_frame.check(frame, NAME))


def split(buf: bytes) -> tuple[list[bytes], int, int]:
    """Whole packets cut from ``buf``, bytes used, noise bytes skipped."""
    return _frame.split(buf, NAME)
