"""Errors about bytes on the wire."""
from ..errors import BusError


class ProtocolError(BusError):
    """Bytes that are not a valid packet of the protocol (bad header, length, instruction or checksum)."""


class ChecksumError(ProtocolError):
    """A packet whose checksum or CRC does not match its contents (noise, a collision, a baud mismatch)."""


class TruncatedError(ProtocolError):
    """Fewer bytes than the packet's length field promises."""
