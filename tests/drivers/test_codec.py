"""Packet codecs: known bytes from the manuals, encode -> decode round trips, and noise that never crashes a decoder."""
import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from drivers import BusError
from drivers.codec import ChecksumError, ProtocolError, TruncatedError
from drivers.codec import dynamixel1 as d1
from drivers.codec import dynamixel2 as dx
from drivers.codec import feetech as ft

ids = st.integers(0, 252)
payload = st.binary(max_size=300)
addr16 = st.integers(0, 0xFFFF)


def test_dynamixel2_ping_matches_the_robotis_manual():
    assert dx.ping(1) == bytes.fromhex("FF FF FD 00 01 03 00 01 19 4E")


def test_dynamixel2_read_packet_from_the_manual():
    # e-manual example: read Present Position (132, 4 bytes) of ID 1
    assert dx.read(1, 132, 4) == bytes.fromhex("FF FF FD 00 01 07 00 02 84 00 04 00 1D 15")


def test_feetech_ping_checksum():
    assert ft.ping(1) == bytes.fromhex("FF FF 01 02 01 FB")


def test_feetech_builders_carry_feetech_codes_and_name_feetech_in_errors():
    # the builders are Dynamixel 1.0's: the bytes and codes here are the Feetech manual's
    assert ft.read(3, 56, 2) == bytes.fromhex("FF FF 03 04 02 38 02 BC")
    assert ft.write(3, 42, b"\x00\x08") == bytes.fromhex("FF FF 03 05 03 2A 00 08 C2")
    for pkt, code in ((ft.ping(1), 0x01), (ft.reg_write(1, 42, b"\x01"), 0x04), (ft.action(), 0x05),
                      (ft.sync_write(42, 2, {1: b"\x00\x08", 2: b"\x00\x04"}), 0x83)):
        assert ft.decode_instruction(pkt).instruction == code
    with pytest.raises(ProtocolError, match="Feetech ID"):
        ft.write(300, 42, b"\x00")


@given(st.binary(max_size=600), st.integers(0, 600))
def test_crc16_matches_the_robotis_sdk_and_can_be_continued(data, cut):
    from dynamixel_sdk import PacketHandler
    want = PacketHandler(2.0).updateCRC(0, list(data), len(data))
    assert dx.crc16(data) == want
    assert dx.crc16(data[cut:], dx.crc16(data[:cut])) == want


def test_stuffing_hides_the_header_inside_a_packet():
    pkt = dx.write(1, 104, b"\xff\xff\xfd\x00")
    assert pkt.count(b"\xff\xff\xfd") == 2 and b"\xff\xff\xfd\xfd" in pkt
    assert dx.decode_instruction(pkt).params == struct.pack("<H", 104) + b"\xff\xff\xfd\x00"
    frames, used, skipped = dx.split(pkt)
    assert frames == [pkt] and used == len(pkt) and skipped == 0


@given(ids, st.sampled_from(dx.INSTRUCTIONS), payload)
def test_dynamixel2_instruction_round_trip(i, inst, params):
    assert dx.decode_instruction(dx.encode_instruction(i, inst, params)) == (i, inst, params)


@given(ids, st.integers(0, 255), payload)
def test_dynamixel2_status_round_trip(i, err, params):
    assert dx.decode_status(dx.encode_status(i, err, params)) == (i, err, params)


@given(st.lists(st.tuples(ids, st.integers(0, 255), st.binary(min_size=4, max_size=4)), min_size=1, max_size=20))
def test_dynamixel2_fast_read_round_trip(items):
    frame = dx.encode_fast_status(items)
    assert [tuple(s) for s in dx.decode_fast_status(frame, [4] * len(items))] == [
        (i, e, d) for i, e, d in items]


@given(addr16, st.integers(1, 8), st.lists(ids, min_size=1, max_size=30, unique=True), st.booleans())
def test_dynamixel2_group_builders_round_trip(addr, n, id_list, fast):
    inst = dx.decode_instruction(dx.sync_read(addr, n, id_list, fast))
    assert inst.instruction == (dx.FAST_SYNC_READ if fast else dx.SYNC_READ)
    assert inst.params == struct.pack("<HH", addr, n) + bytes(id_list)
    data = {i: bytes((i,)) * n for i in id_list}
    sw = dx.decode_instruction(dx.sync_write(addr, n, data))
    assert sw.id == dx.BROADCAST_ID and sw.params[4:] == b"".join(bytes((i,)) + d for i, d in data.items())
    br = dx.decode_instruction(dx.bulk_read([(i, addr, n) for i in id_list]))
    assert list(struct.iter_unpack("<BHH", br.params)) == [(i, addr, n) for i in id_list]
    bw = dx.decode_instruction(dx.bulk_write([(i, addr, d) for i, d in data.items()]))
    assert bw.instruction == dx.BULK_WRITE and len(bw.params) == len(id_list) * (5 + n)


@given(ids, st.sampled_from(d1.INSTRUCTIONS), st.binary(max_size=253))
def test_dynamixel1_round_trip(i, inst, params):
    assert d1.decode_instruction(d1.encode_instruction(i, inst, params)) == (i, inst, params)
    assert d1.decode_status(d1.encode_status(i, inst & 0x7F, params)) == (i, inst & 0x7F, params)


@given(ids, st.sampled_from(ft.INSTRUCTIONS), st.binary(max_size=253), st.sampled_from(["little", "big"]))
def test_feetech_round_trip(i, inst, params, order):
    assert ft.decode_instruction(ft.encode_instruction(i, inst, params)) == (i, inst, params)
    assert ft.decode_status(ft.encode_status(i, 0, params)) == (i, 0, params)
    assert int.from_bytes(ft.word(0x1234, order), order) == 0x1234


@given(st.integers(0, 255), st.integers(1, 4), st.lists(ids, min_size=1, max_size=20, unique=True))
def test_feetech_sync_builders_round_trip(addr, n, id_list):
    assert ft.decode_instruction(ft.sync_read(addr, n, id_list)).params == bytes((addr, n)) + bytes(id_list)
    sw = ft.decode_instruction(ft.sync_write(addr, n, {i: bytes(n) for i in id_list}))
    assert sw.instruction == ft.SYNC_WRITE and len(sw.params) == 2 + len(id_list) * (n + 1)


DECODERS = [dx.decode_instruction, dx.decode_status, d1.decode_instruction, d1.decode_status,
            ft.decode_instruction, ft.decode_status]


@settings(max_examples=300)
@given(st.binary(max_size=64))
def test_random_bytes_only_ever_raise_protocol_errors(data):
    for decode in DECODERS:
        try:
            decode(data)
        except ProtocolError:
            pass
    for split in (dx.split, d1.split, ft.split):
        frames, used, skipped = split(data)
        assert 0 <= skipped <= used <= len(data)


@settings(max_examples=200)
@given(st.binary(max_size=40), st.binary(max_size=40), ids, st.binary(max_size=20))
def test_a_packet_is_found_between_noise(before, after, i, params):
    pkt = dx.write(i, 116, params)
    frames, used, _ = dx.split(b"\x00" + before + pkt + after)
    assert pkt in frames


@given(ids, st.binary(min_size=1, max_size=20), st.data())
def test_any_flipped_bit_is_caught(i, params, data):
    pkt = bytearray(dx.write(i, 116, params))
    k = data.draw(st.integers(0, len(pkt) - 1))
    pkt[k] ^= 1 << data.draw(st.integers(0, 7))
    with pytest.raises(ProtocolError):
        dx.decode_instruction(bytes(pkt))


def test_errors_say_what_is_wrong_and_are_bus_errors():
    bad = bytearray(dx.ping(1))
    bad[-1] ^= 0xFF
    with pytest.raises(ChecksumError, match="CRC mismatch"):
        dx.decode_instruction(bytes(bad))
    with pytest.raises(TruncatedError, match="truncated"):
        ft.decode_status(ft.encode_status(1, 0, b"\x01\x02")[:-1])
    with pytest.raises(ProtocolError, match="expected a status packet"):
        dx.decode_status(dx.ping(1))
    assert issubclass(ProtocolError, BusError)
    with pytest.raises(ProtocolError, match="ID must be"):
        dx.encode_instruction(300, dx.PING)
