"""What every protocol's codec shares: the tuples a decoder hands back, and the scan that cuts a byte stream into
packets (resynchronising after noise)."""
from __future__ import annotations

from typing import Callable, NamedTuple

from .errors import ProtocolError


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


def split_frames(buf: bytes, header: bytes, length: Callable[[bytes, int], int | None],
                 intact: Callable[[bytes], bool]) -> tuple[list[bytes], int, int]:
    """Cut a byte stream into whole packets: ``(frames, consumed, skipped)``.

    ``length(buf, start)`` is the total length of the packet whose ``header`` starts at ``start`` (None while its
    length field has not arrived; ProtocolError for an impossible one), ``intact(frame)`` its checksum or CRC test.
    ``consumed`` bytes of ``buf`` are used up (whole packets plus ``skipped`` bytes of noise before headers); the
    rest is an incomplete packet to keep (with any bytes that may be the start of a header). A packet whose length
    or checksum is wrong is not returned: its first byte counts as noise and the scan resumes after it, which is
    how a servo resynchronises after a corrupted byte."""
    frames: list[bytes] = []
    pos = skipped = 0
    end = len(buf)
    while True:
        h = buf.find(header, pos)
        if h < 0:
            keep = max(pos, end - (len(header) - 1))  # a header may straddle the end of what has arrived
            skipped += keep - pos
            return frames, keep, skipped
        skipped += h - pos
        try:
            n = length(buf, h)
        except ProtocolError:
            skipped += 1
            pos = h + 1
            continue
        if n is None or h + n > end:
            return frames, h, skipped
        frame = bytes(buf[h:h + n])
        if not intact(frame):
            skipped += 1
            pos = h + 1
            continue
        frames.append(frame)
        pos = h + n
