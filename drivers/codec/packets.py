"""What a decoder hands back, the same for every protocol: an instruction packet and a status packet."""
from __future__ import annotations

from typing import NamedTuple


class Instruction(NamedTuple):
    id: int
    instruction: int
    params: bytes


class Status(NamedTuple):
    """A servo's reply: ``error`` is the protocol's error byte (Dynamixel 2.0's error field, the 1.0 and Feetech
    frames' instruction slot)."""
    id: int
    error: int
    params: bytes
