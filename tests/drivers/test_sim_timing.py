"""Wire timing: bytes arrive when a real half-duplex wire would deliver them (10 bits a byte, plus return delay).

A fake wire clock makes the arrival times exact, so these are checks of the schedule, not of this machine's speed.
"""
import dynamixel_sdk as dxl

import drivers.sim as sim
from drivers.codec import dynamixel2 as dx
from drivers.codec import feetech as ft
from drivers.sim import SimBus

from .conftest import FakeClock

US = 1e-6


def timed_bus(protocol="dynamixel2", model="xl430-w250", ids="1-20", baud=1_000_000, delay=None):
    wire = FakeClock()
    bus = SimBus(protocol, model, ids, baud=baud, wire_clock=wire, wire_timing=True)
    if delay is not None:
        for s in bus.servos:
            s.set("Return_Delay_Time", delay)
    return bus, wire


def test_sync_read_of_20_arrives_byte_by_byte_at_the_baud():
    bus, wire = timed_bus(delay=0)
    bus.write(dx.sync_read(132, 4, range(1, 21)))          # 34 bytes out, then 20 replies of 15 bytes
    wire.t = 340 * US - 1e-9
    assert bus.in_waiting() == 0
    wire.t = 350 * US + 1e-9
    assert bus.in_waiting() == 1
    wire.t = (340 + 150 * 10) * US + 1e-9
    assert bus.in_waiting() == 150
    wire.t = (340 + 3000) * US - 1e-9
    assert bus.in_waiting() == 299
    wire.t = (340 + 3000) * US + 1e-9
    assert len(dx.split(bus.read())[0]) == 20


def test_return_delay_is_waited_before_each_reply():
    bus, wire = timed_bus()                                 # factory return delay: 250 x 2 us
    bus.write(dx.sync_read(132, 4, range(1, 21)))
    end = (340 + 20 * (500 + 150)) * US
    wire.t = end - 1e-9
    assert bus.in_waiting() == 299
    wire.t = end + 1e-9
    assert bus.in_waiting() == 300


def test_a_read_write_cycle_takes_the_wire_limit():
    # REFERENCE: a Dynamixel read+write cycle is 28 + 21N bytes; N = 20 at 1 Mbaud is 4.48 ms (223 Hz).
    bus, wire = timed_bus(delay=0)
    bus.write(dx.sync_write(116, 4, {i: (2048).to_bytes(4, "little") for i in range(1, 21)}))
    bus.write(dx.sync_read(132, 4, range(1, 21)))
    wire.t = (28 + 21 * 20) * 10 * US - 1e-9
    assert bus.in_waiting() == 299
    wire.t = (28 + 21 * 20) * 10 * US + 1e-9
    assert bus.in_waiting() == 300


def test_a_later_request_waits_for_the_wire():
    bus, wire = timed_bus(delay=0, ids="1")
    bus.write(dx.read(1, 132, 4))                           # 14 bytes out, 15 back
    bus.write(dx.ping(1))                                   # queued behind them: 10 out, 14 back
    wire.t = (14 + 15 + 10 + 14) * 10 * US + 1e-9
    frames = dx.split(bus.read())[0]
    assert [dx.decode_status(f).params for f in frames] == [(2048).to_bytes(4, "little"),
                                                            (1060).to_bytes(2, "little") + b"\x2d"]


def test_feetech_timing_and_a_faster_baud():
    bus, wire = timed_bus("feetech-sts", "sts3215", "1-6", baud=500_000, delay=0)
    bus.write(ft.sync_read(56, 2, range(1, 7)))             # 8 + 6 bytes out, 6 x 8 bytes back
    done = (14 + 48) * 20 * US
    wire.t = done - 1e-9
    assert bus.in_waiting() == 47
    wire.t = done + 1e-9
    assert bus.in_waiting() == 48


def test_sdk_reads_succeed_on_a_timed_wire():
    url = "sim://dynamixel2?model=xl430-w250&ids=1-20&wire_timing=1&name=timed"
    try:
        port = sim.url_port_handler(dxl.PortHandler, url)
        assert port.openPort()
        ph = dxl.PacketHandler(2.0)
        gr = dxl.GroupSyncRead(port, ph, 132, 4)
        for i in range(1, 21):
            gr.addParam(i)
        assert gr.txRxPacket() == dxl.COMM_SUCCESS
        assert [gr.getData(i, 132, 4) for i in range(1, 21)] == [2048] * 20
        assert sim.bus_for_url(url).wire.timing
    finally:
        sim.forget(url)
