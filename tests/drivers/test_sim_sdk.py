"""The unmodified vendor SDKs (dynamixel_sdk, scservo_sdk) against both endpoints: sim:// URL and pseudo-terminal."""
import math

import dynamixel_sdk as dxl
import pytest
import scservo_sdk as scs

import drivers.sim as sim
from drivers.sim import PtyEndpoint, SimBus


IDS = list(range(1, 21))


@pytest.fixture(autouse=True)
def patient_sdk(monkeypatch):
    """The SDKs time out after 2 x LATENCY_TIMER + 2 ms (34 ms), sized for a USB adapter. Here the serving thread
    shares the process (and a loaded 2-core machine) with the busy-polling SDK and can miss that by a scheduling
    slice; nothing in this file expects a timeout, so give them the headroom of a slower adapter."""
    monkeypatch.setattr(dxl.port_handler, "LATENCY_TIMER", 100)
    monkeypatch.setattr(scs.port_handler, "LATENCY_TIMER", 100)


@pytest.fixture(params=["url", "pty"])
def dxl_port(request, clock):
    """(PortHandler, SimBus) for 20 XL430s on a fake physics clock, through a URL or a pty."""
    bus = SimBus("dynamixel2", "xl430-w250", "1-20", clock=clock)
    if request.param == "url":
        url = f"sim://dynamixel2?name={request.node.name}"
        sim.register(url, bus)
        port = sim.url_port_handler(dxl.PortHandler, url)
        assert port.openPort()
        yield port, bus
        port.closePort()
        sim.forget(url)
    else:
        with PtyEndpoint(bus) as ep:
            port = dxl.PortHandler(ep.path)
            assert port.openPort()
            yield port, bus
            port.closePort()


def test_ping_read_write(dxl_port):
    port, bus = dxl_port
    ph = dxl.PacketHandler(2.0)
    for i in (1, 20):
        assert ph.ping(port, i) == (1060, dxl.COMM_SUCCESS, 0)
    assert ph.read4ByteTxRx(port, 7, 132) == (2048, dxl.COMM_SUCCESS, 0)
    assert ph.write1ByteTxRx(port, 7, 65, 1) == (dxl.COMM_SUCCESS, 0)
    assert ph.read1ByteTxRx(port, 7, 65) == (1, dxl.COMM_SUCCESS, 0)
    assert bus.servo(7).mem[65] == 1


def test_eeprom_refusal_reaches_the_sdk(dxl_port):
    port, bus = dxl_port
    ph = dxl.PacketHandler(2.0)
    assert ph.write1ByteTxRx(port, 4, 64, 1) == (dxl.COMM_SUCCESS, 0)
    result, error = ph.write1ByteTxRx(port, 4, 11, 4)          # Operating Mode is EEPROM
    assert result == dxl.COMM_SUCCESS and error == 7
    assert "not available to target address" in ph.getRxPacketError(error)
    assert bus.servo(4).get("Operating_Mode") == 3


def test_sync_read_and_write_of_20_servos_and_motion_over_time(dxl_port, clock):
    port, bus = dxl_port
    ph = dxl.PacketHandler(2.0)
    torque = dxl.GroupSyncWrite(port, ph, 64, 1)
    goal = dxl.GroupSyncWrite(port, ph, 116, 4)
    read = dxl.GroupSyncRead(port, ph, 132, 4)
    for i in IDS:
        torque.addParam(i, [1])
        goal.addParam(i, list((2048 + 50 * i).to_bytes(4, "little")))
        read.addParam(i)
    assert torque.txPacket() == dxl.COMM_SUCCESS
    assert goal.txPacket() == dxl.COMM_SUCCESS
    assert read.txRxPacket() == dxl.COMM_SUCCESS
    assert [read.getData(i, 132, 4) for i in IDS] == [2048] * 20     # no time has passed yet
    clock.t += 0.02
    assert read.txRxPacket() == dxl.COMM_SUCCESS
    part = [read.getData(i, 132, 4) for i in IDS]
    assert all(2048 < p < 2048 + 50 * i for p, i in zip(part, IDS))
    clock.t += 2.0
    assert read.txRxPacket() == dxl.COMM_SUCCESS
    assert [read.getData(i, 132, 4) for i in IDS] == [2048 + 50 * i for i in IDS]
    assert read.fastSyncRead() == dxl.COMM_SUCCESS
    assert [read.getData(i, 132, 4) for i in IDS] == [2048 + 50 * i for i in IDS]


def test_torque_off_servo_follows_the_hand(dxl_port, clock):
    port, bus = dxl_port
    ph = dxl.PacketHandler(2.0)
    bus.servo(12).move_by_hand(-0.75)
    clock.t += 0.01
    value, result, _ = ph.read4ByteTxRx(port, 12, 132)
    assert result == dxl.COMM_SUCCESS and value == round(2048 - 0.75 * 4096 / (2 * math.pi))


def test_bulk_read_and_write(dxl_port, clock):
    port, bus = dxl_port
    ph = dxl.PacketHandler(2.0)
    bw = dxl.GroupBulkWrite(port, ph)
    bw.addParam(3, 65, 1, [1])
    bw.addParam(5, 104, 4, [10, 0, 0, 0])
    assert bw.txPacket() == dxl.COMM_SUCCESS
    br = dxl.GroupBulkRead(port, ph)
    br.addParam(3, 65, 1)
    br.addParam(5, 104, 4)
    assert br.txRxPacket() == dxl.COMM_SUCCESS
    assert br.getData(3, 65, 1) == 1 and br.getData(5, 104, 4) == 10


def test_scservo_sdk_sts_over_url_and_pty(clock):
    for kind in ("url", "pty"):
        bus = SimBus("feetech-sts", "sts3215", "1-20", clock=clock)
        ep = None
        if kind == "url":
            url = "sim://feetech-sts?name=sdk-sts"
            sim.register(url, bus)
            port = sim.url_port_handler(scs.PortHandler, url)
        else:
            ep = PtyEndpoint(bus).start()
            port = scs.PortHandler(ep.path)
        try:
            assert port.openPort()
            ph = scs.PacketHandler(0)
            assert ph.ping(port, 20) == (777, scs.COMM_SUCCESS, 0)
            bus.servo(2).move_by_hand(0.5)
            clock.t += 0.01
            gr = scs.GroupSyncRead(port, ph, 56, 2)
            for i in IDS:
                gr.addParam(i)
            assert gr.txRxPacket() == scs.COMM_SUCCESS
            hand = round(2048 + 0.5 * 4096 / 2 / math.pi)
            assert [gr.getData(i, 56, 2) for i in IDS] == [2048, hand] + [2048] * 18
            torque = scs.GroupSyncWrite(port, ph, 40, 1)
            goal = scs.GroupSyncWrite(port, ph, 42, 2)
            for i in IDS:
                torque.addParam(i, [1])
                goal.addParam(i, list((1000 + 100 * i).to_bytes(2, "little")))
            assert torque.txPacket() == scs.COMM_SUCCESS and goal.txPacket() == scs.COMM_SUCCESS
            assert ph.ping(port, 1)[1] == scs.COMM_SUCCESS   # a round trip: the writes are in before time moves
            clock.t += 0.05
            assert gr.txRxPacket() == scs.COMM_SUCCESS
            assert all(gr.getData(i, 56, 2) not in (1000 + 100 * i, 2048) for i in IDS if i != 2)  # on the way
            clock.t += 3.0
            assert gr.txRxPacket() == scs.COMM_SUCCESS
            assert [gr.getData(i, 56, 2) for i in IDS] == [1000 + 100 * i for i in IDS]
            port.closePort()
        finally:
            if ep:
                ep.close()
            sim.forget("sim://feetech-sts?name=sdk-sts")


def test_scservo_sdk_scs_big_endian(clock):
    bus = SimBus("feetech-scs", "scs0009", "1-2", clock=clock)
    sim.register("sim://feetech-scs?name=sdk-scs", bus)
    port = sim.url_port_handler(scs.PortHandler, "sim://feetech-scs?name=sdk-scs")
    try:
        assert port.openPort()
        ph = scs.PacketHandler(1)                                    # flips the SDK's global byte order
        assert ph.ping(port, 2) == (1284, scs.COMM_SUCCESS, 0)
        assert ph.write1ByteTxRx(port, 2, 40, 1) == (scs.COMM_SUCCESS, 0)
        assert ph.write2ByteTxRx(port, 2, 42, 700) == (scs.COMM_SUCCESS, 0)
        clock.t += 2.0
        assert ph.read2ByteTxRx(port, 2, 56) == (700, scs.COMM_SUCCESS, 0)
        assert bus.servo(2).mem[56:58] == (700).to_bytes(2, "big")
    finally:
        scs.PacketHandler(0)
        sim.forget("sim://feetech-scs?name=sdk-scs")


def test_dynamixel_sdk_protocol1_ax12(clock):
    bus = SimBus("dynamixel1", "ax-12a", "1-4", clock=clock)
    with PtyEndpoint(bus) as ep:
        port = dxl.PortHandler(ep.path)
        assert port.openPort()
        ph = dxl.PacketHandler(1.0)
        assert ph.ping(port, 4) == (12, dxl.COMM_SUCCESS, 0)
        assert ph.write1ByteTxRx(port, 3, 24, 1) == (dxl.COMM_SUCCESS, 0)
        gw = dxl.GroupSyncWrite(port, ph, 30, 2)
        for i in range(1, 5):
            gw.addParam(i, [0x20, 0x03])                             # 800
        assert gw.txPacket() == dxl.COMM_SUCCESS
        assert ph.ping(port, 1)[1] == dxl.COMM_SUCCESS       # a round trip: the write is in before time moves
        clock.t += 2.0
        assert ph.read2ByteTxRx(port, 3, 36) == (800, dxl.COMM_SUCCESS, 0)
        assert ph.read2ByteTxRx(port, 2, 36) == (512, dxl.COMM_SUCCESS, 0)   # torque off: goal ignored
        result, error = ph.write2ByteTxRx(port, 3, 30, 1100)
        assert result == dxl.COMM_SUCCESS and error & 0x02                   # angle limit error
        port.closePort()


def test_same_url_reaches_the_same_servos_and_baud_must_match():
    import serial

    from drivers.codec import dynamixel2 as dx
    url = "sim://dynamixel2?model=xl430-w250&ids=1-3&name=shared"
    try:
        a = serial.serial_for_url(url, baudrate=1_000_000, timeout=0)
        b = serial.serial_for_url(url, baudrate=1_000_000, timeout=0)
        assert sim.bus_for_url(url) is sim.bus_for_url(url)
        a.write(dx.write(2, 65, b"\x01"))
        a.reset_input_buffer()
        b.write(dx.read(2, 65, 1))
        assert dx.decode_status(b.read(100)).params == b"\x01"
        b.baudrate = 57600                                           # servos stay at 1 Mbaud: nobody hears
        b.write(dx.ping(2))
        assert b.read(100) == b""
    finally:
        sim.forget(url)
