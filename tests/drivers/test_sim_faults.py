"""Injected faults as a driver meets them: lost, corrupted, late and garbled replies, unplugged servos, bad specs."""
import dynamixel_sdk as dxl
import pytest

import drivers.sim as sim
from drivers import BusError
from drivers.codec import ProtocolError
from drivers.codec import dynamixel2 as dx
from drivers.sim import Faults, SimBus


@pytest.fixture
def sdk():
    """(PortHandler, PacketHandler, SimBus) on a fresh 4-servo URL bus."""
    url = "sim://dynamixel2?name=faults"
    bus = sim.register(url, SimBus("dynamixel2", "xl430-w250", "1-4"))
    port = sim.url_port_handler(dxl.PortHandler, url)
    assert port.openPort()
    yield port, dxl.PacketHandler(2.0), bus
    port.closePort()
    sim.forget(url)


def test_dropped_reply_is_a_timeout(sdk):
    port, ph, bus = sdk
    bus.faults.drop = 1.0
    assert ph.read4ByteTxRx(port, 1, 132)[1] == dxl.COMM_RX_TIMEOUT
    bus.faults.drop = 0.0
    assert ph.read4ByteTxRx(port, 1, 132) == (2048, dxl.COMM_SUCCESS, 0)
    assert bus.stats["dropped"] == 1


def test_corrupted_reply_fails_its_crc():
    bus = SimBus("dynamixel2", "xl430-w250", "1", faults="corrupt=1.0,seed=4")
    for _ in range(20):
        bus.write(dx.read(1, 132, 4))
        with pytest.raises(ProtocolError):
            dx.decode_status(bus.read())
    assert bus.stats["corrupted"] == 20


def test_corrupted_reply_never_reads_as_success_through_the_sdk(sdk):
    port, ph, bus = sdk
    bus.faults.corrupt = 1.0
    results = {ph.read4ByteTxRx(port, 2, 132)[1] for _ in range(3)}
    assert dxl.COMM_SUCCESS not in results and results <= {dxl.COMM_RX_CORRUPT, dxl.COMM_RX_TIMEOUT}


def test_late_reply_arrives_after_the_input_was_cleared():
    wire = FakeClock()
    bus = SimBus("dynamixel2", "xl430-w250", "1", wire_clock=wire, faults="late=1.0,late_s=0.05")
    bus.write(dx.read(1, 132, 4))
    wire.t = 0.049
    assert bus.in_waiting() == 0
    bus.reset_input()                      # what an SDK does before its next request
    wire.t = 0.05
    assert dx.decode_status(bus.read()).params == (2048).to_bytes(4, "little")   # the stale answer shows up
    assert bus.stats["late"] == 1


def test_unplugged_servo_is_silent_and_comes_back_power_cycled(sdk):
    port, ph, bus = sdk
    assert ph.write1ByteTxRx(port, 3, 64, 1) == (dxl.COMM_SUCCESS, 0)
    bus.unplug(3)
    assert ph.ping(port, 3)[1] == dxl.COMM_RX_TIMEOUT
    gr = dxl.GroupSyncRead(port, ph, 132, 4)
    for i in (1, 2, 3, 4):
        gr.addParam(i)
    assert gr.txRxPacket() != dxl.COMM_SUCCESS            # one silent servo fails the whole group
    bus.plug(3)
    assert ph.ping(port, 3) == (1060, dxl.COMM_SUCCESS, 0)
    assert ph.read1ByteTxRx(port, 3, 64) == (0, dxl.COMM_SUCCESS, 0)   # came back with torque off


def test_two_servos_with_one_id_garble_their_replies(sdk):
    port, ph, bus = sdk
    bus.add_servo(2)
    assert ph.read4ByteTxRx(port, 2, 132)[1] != dxl.COMM_SUCCESS
    assert ph.ping(port, 1) == (1060, dxl.COMM_SUCCESS, 0)   # the others are fine
    assert bus.stats["garbled"] >= 1
    assert ph.write1ByteTxRx(port, 2, 65, 1)[0] != dxl.COMM_SUCCESS
    assert [s.mem[65] for s in bus.servos if s.id == 2] == [1, 1]   # both obeyed the write


def test_drop_rate_is_what_was_asked_and_reproducible():
    fates = []
    for _ in range(2):
        bus = SimBus("dynamixel2", "xl430-w250", "1", faults="drop=0.2,seed=11")
        got = 0
        for _ in range(500):
            bus.write(dx.ping(1))
            got += bool(bus.read())
        fates.append(got)
    assert fates[0] == fates[1]
    assert 350 < fates[0] < 450


def test_corrupted_request_is_ignored_and_the_next_one_answered():
    bus = SimBus("dynamixel2", "xl430-w250", "1")
    bad = bytearray(dx.write(1, 65, b"\x01"))
    bad[-3] ^= 0x01
    bus.write(bytes(bad))
    assert bus.read() == b"" and bus.servo(1).mem[65] == 0
    bus.write(dx.ping(1))
    assert dx.decode_status(bus.read()).id == 1
    assert bus.stats["noise_bytes"] > 0


@pytest.mark.parametrize("spec, message", [("drop=2", "not a probability"), ("foo=1", "bad fault 'foo=1'"),
                                           ("drop", "use key=value"), ("sag=x", "is not a number")])
def test_bad_fault_specs_say_what_is_wrong(spec, message):
    with pytest.raises(BusError, match=message):
        Faults.parse(spec)


def test_bad_urls_say_what_is_wrong():
    with pytest.raises(BusError, match="unknown protocol 'canbus'"):
        sim.parse_url("sim://canbus?ids=1")
    with pytest.raises(BusError, match="unknown option 'speed'"):
        sim.parse_url("sim://dynamixel2?speed=3")
    import serial
    with pytest.raises(serial.SerialException, match="unknown servo model"):
        serial.serial_for_url("sim://dynamixel2?model=nope&ids=1")


# --- whatever arrives on the wire, a simulated bus never raises: servos answer, ignore or report errors ----------
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from drivers.codec import dynamixel1 as d1  # noqa: E402
from drivers.codec import feetech as ft  # noqa: E402

from .conftest import FakeClock

BUSES = [("dynamixel2", "xl430-w250", dx), ("dynamixel1", "ax-12a", d1), ("feetech-sts", "sts3215", ft),
         ("feetech-scs", "scs0009", ft)]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.binary(max_size=40), max_size=8))
def test_random_bytes_never_crash_a_bus(chunks):
    for protocol, model, _ in BUSES:
        bus = SimBus(protocol, model, "1-3")
        for c in chunks:
            bus.write(c)
        bus.read()


@settings(max_examples=150, deadline=None)
@given(st.sampled_from(range(len(BUSES))), st.sampled_from([0, 1, 2, 3, 0xFE]), st.integers(0, 255),
       st.binary(max_size=24))
def test_any_well_framed_instruction_is_handled(k, dev_id, inst, params):
    protocol, model, codec = BUSES[k]
    bus = SimBus(protocol, model, "1-3")
    bus.write(codec.encode_instruction(dev_id, inst, params))
    frames, _, skipped = codec.split(bus.read())
    assert skipped == 0
    for f in frames:
        if protocol == "dynamixel2" and f[4] == dx.BROADCAST_ID:
            continue                                   # a fast-read reply: one packet for the whole group
        assert codec.decode_status(f).id in (1, 2, 3)


def test_faults_and_timing_from_a_url():
    url = "sim://feetech-sts?model=sts3215&ids=1-6&name=urlfaults&wire_timing=1&fault=drop=0.25,late=0.1,seed=3"
    try:
        bus = sim.bus_for_url(url)
        assert (bus.faults.drop, bus.faults.late, bus.faults.seed) == (0.25, 0.1, 3)
        assert bus.wire.timing and [s.id for s in bus.servos] == [1, 2, 3, 4, 5, 6]
    finally:
        sim.forget(url)


def test_a_packet_with_a_corrupted_length_is_dropped_after_the_packet_timeout():
    wire = FakeClock()
    bus = SimBus("dynamixel2", "xl430-w250", "1", wire_clock=wire)
    bad = bytearray(dx.ping(1))
    bad[6] = 0x01                                    # LEN_H: now promises 256 more bytes
    bus.write(bytes(bad))
    bus.write(dx.ping(1))
    assert bus.read() == b""                         # still waiting for the long packet
    wire.t = 0.02
    bus.write(dx.ping(1))
    assert dx.decode_status(bus.read()).id == 1


def test_duplicate_ids_garble_a_broadcast_ping_too():
    bus = SimBus("dynamixel2", "xl430-w250", "1-3")
    bus.add_servo(2)
    bus.write(dx.ping(dx.BROADCAST_ID))
    frames, _, skipped = dx.split(bus.read())
    assert sorted(dx.decode_status(f).id for f in frames) == [1, 3] and skipped > 0
