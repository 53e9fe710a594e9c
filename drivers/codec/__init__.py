"""Packet codecs, one module per wire protocol: bytes in, named tuples out, and back.

``dynamixel2`` (CRC-16, byte stuffing), ``dynamixel1`` (8-bit checksum frame, also used by Feetech) and ``feetech``
(STS little-endian, SCS big-endian). Every decoder raises :class:`ProtocolError` (a :class:`drivers.BusError`) on
bytes it cannot accept, never anything else.
"""
from .errors import ChecksumError, ProtocolError, TruncatedError

__all__ = ["ProtocolError", "ChecksumError", "TruncatedError"]
