"""A group's Sync Read and Sync Write framed once (drivers.codec.group): the same bytes as the general codecs, and
a reply check that passes exactly the replies the general decoders accept."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from drivers.codec import dynamixel2 as dx
from drivers.codec import feetech as ft
from drivers.codec.group import SyncRead, SyncWrite

FRAMES = {"dynamixel2": dx, "feetech": ft}
FORMATS = [(1, "u1", "<B"), (2, "<u2", "<H"), (2, "<i2", "<h"), (4, "<u4", "<I"), (4, "<i4", "<i"),
           (2, ">u2", ">H")]


def group(draw_ids):
    return st.lists(st.integers(0, 252), min_size=1, max_size=draw_ids, unique=True)


@st.composite
def reads(draw):
    frame = draw(st.sampled_from(sorted(FRAMES)))
    size, dtype, _ = draw(st.sampled_from(FORMATS))
    ids = draw(group(20))
    lo, hi = np.iinfo(np.dtype(dtype)).min, np.iinfo(np.dtype(dtype)).max
    values = draw(st.lists(st.integers(int(lo), int(hi)), min_size=len(ids), max_size=len(ids)))
    addr = draw(st.integers(0, 255))
    return frame, size, dtype, ids, values, addr


def replies(frame, dtype, ids, values, errors=None):
    codec = FRAMES[frame]
    errors = errors or [0] * len(ids)
    return b"".join(codec.encode_status(i, e, np.array([v], dtype).tobytes())
                    for i, v, e in zip(ids, values, errors))


@settings(max_examples=150)
@given(reads())
def test_request_and_replies_match_the_general_codec(case):
    frame, size, dtype, ids, values, addr = case
    rd = SyncRead(frame, ids, addr, size, dtype)
    if rd.request is not None:   # None only where the request would need byte stuffing
        assert rd.request == FRAMES[frame].sync_read(addr, size, ids)
    buf = replies(frame, dtype, ids, values)
    if len(buf) != rd.reply_len:  # a stuffed Dynamixel reply is longer: left to the packet-by-packet path
        assert frame == "dynamixel2" and b"\xff\xff\xfd\xfd" in buf
        assert rd.values(buf) is None
        return
    got = rd.values(buf)
    assert got.dtype == np.int64 and got.tolist() == values
    assert rd.errors(buf) == bytes(len(ids))


@settings(max_examples=150)
@given(reads(), st.data())
def test_any_flipped_bit_or_wrong_length_is_refused(case, data):
    frame, size, dtype, ids, values, addr = case
    rd = SyncRead(frame, ids, addr, size, dtype)
    buf = replies(frame, dtype, ids, values)
    if len(buf) != rd.reply_len:
        return
    k = data.draw(st.integers(0, len(buf) - 1))
    bit = data.draw(st.integers(0, 7))
    bad = bytearray(buf)
    bad[k] ^= 1 << bit
    assert rd.values(bytes(bad)) is None
    assert rd.values(buf[:-1]) is None and rd.values(buf + b"\x00") is None


@pytest.mark.parametrize("frame", sorted(FRAMES))
def test_replies_out_of_order_or_from_another_servo_are_refused(frame):
    ids = [3, 4, 5]
    rd = SyncRead(frame, ids, 56, 2, "<u2")
    assert rd.values(replies(frame, "<u2", [4, 3, 5], [1, 2, 3])) is None
    assert rd.values(replies(frame, "<u2", [3, 4, 6], [1, 2, 3])) is None
    assert rd.values(replies(frame, "<u2", [3, 4, 5], [1, 2, 3])).tolist() == [1, 2, 3]


@pytest.mark.parametrize("frame", sorted(FRAMES))
def test_error_bytes_are_kept_for_the_caller(frame):
    ids = [1, 2, 3]
    buf = replies(frame, "<u2", ids, [10, 20, 30], errors=[0, 0x20, 0])
    rd = SyncRead(frame, ids, 56, 2, "<u2")
    assert rd.values(buf).tolist() == [10, 20, 30] and rd.errors(buf) == b"\x00\x20\x00"


def test_without_a_dtype_the_data_bytes_come_back():
    buf = replies("feetech", ">u2", [7, 8], [0x0102, 0x0304])
    rows = SyncRead("feetech", [7, 8], 56, 2).values(buf)
    assert rows.shape == (2, 2) and rows.tobytes() == b"\x01\x02\x03\x04"


@settings(max_examples=150)
@given(reads())
def test_sync_write_is_the_general_codecs_packet(case):
    frame, size, dtype, ids, values, addr = case
    fmt = next(f for s, d, f in FORMATS if d == dtype)
    w = SyncWrite(frame, ids, addr, size, fmt)
    want = FRAMES[frame].sync_write(addr, size, {i: np.array([v], dtype).tobytes() for i, v in zip(ids, values)})
    pkt = w.packet(values)
    if pkt is None:   # only where the general codec had to stuff the packet
        assert frame == "dynamixel2" and b"\xff\xff\xfd\xfd" in want[3:]
    else:
        assert pkt == want and len(pkt) == w.length
    assert w.packet(values) == pkt   # the reused argument list carries nothing over
