"""The real scservo_sdk (Feetech STS little-endian, SCS big-endian) and dynamixel_sdk Protocol 1.0 (AX-12A),
driven by drivers.feetech / drivers.dynamixel against simulated servos behind pseudo-terminals."""
import math
import threading

import numpy as np
import pytest
import scservo_sdk

from drivers import NoReply, ServoError, open_bus
from drivers.sim import PtyEndpoint, SimBus

TICKS_PER_RAD = 4096 / (2 * math.pi)
IDS = list(range(1, 21))


class FakeClock:
    def __init__(self):
        self.t = 50.0

    def __call__(self):
        return self.t


@pytest.fixture
def pty_bus():
    """Open (sim, bus, clock) on a pty for a protocol/model/ids; everything is closed afterwards."""
    opened = []

    def make(protocol, model, ids="1-20"):
        clock = FakeClock()
        sim = SimBus(protocol, model, ids, clock=clock)
        ep = PtyEndpoint(sim).start()
        bus = open_bus(ep.path, protocol)
        opened.append((bus, ep))
        return sim, bus, clock

    yield make
    for bus, ep in opened:
        bus.close()
        ep.stop()


def settle(sim, clock, dt=0.01):
    clock.t += dt
    sim.step()


def test_sts_scan_sync_read_and_sync_write_of_20(pty_bus):
    sim, bus, clock = pty_bus("feetech-sts", "sts3215")
    assert bus.scan(range(0, 23)) == [{"id": i, "model": "sts3215", "model_number": 777} for i in IDS]
    angles = np.linspace(-2.0, 2.5, 20)
    for i, a in zip(IDS, angles):
        sim.servo(i).move_by_hand(float(a))
    settle(sim, clock)
    assert np.abs(bus.sync_read(IDS, "Present_Position") - (2048 + angles * TICKS_PER_RAD)).max() <= 1
    goals = np.arange(100, 4000, 195)
    bus.sync_write(IDS, "Goal_Position", goals)
    assert bus.sync_read(IDS, "Goal_Position").tolist() == goals.tolist()
    assert [sim.servo(i).get("Goal_Position") for i in IDS] == goals.tolist()


def test_sts_torque_off_then_on_moves_toward_the_goal(pty_bus):
    sim, bus, clock = pty_bus("feetech-sts", "sts3215", "1-6")
    ids = list(range(1, 7))
    bus.sync_write(ids, "Goal_Position", 3000)
    settle(sim, clock, 0.5)
    assert bus.sync_read(ids, "Present_Position").tolist() == [2048] * 6  # torque off: goals do nothing
    bus.torque(ids, True)
    bus.sync_write(ids, "Goal_Position", 3000)
    dist = []
    for _ in range(40):
        settle(sim, clock, 0.02)
        dist.append(np.abs(3000 - bus.sync_read(ids, "Present_Position")).max())
    assert dist[0] > 100 and all(b <= a for a, b in zip(dist, dist[1:])) and dist[-1] <= 2


def test_scs_is_big_endian_and_the_global_byte_order_cannot_leak(pty_bus):
    sts_sim, sts, _ = pty_bus("feetech-sts", "sts3215", "1-6")
    scs_sim, scs, _ = pty_bus("feetech-scs", "scs0009", "1-6")
    scs.write(2, "Goal_Position", 0x0102)  # 258: byte-swapped it would be 513
    assert scs_sim.servo(2).get("Goal_Position") == 258 and scs.read(2, "Goal_Position") == 258
    sts.write(2, "Goal_Position", 0x0102)
    assert sts_sim.servo(2).get("Goal_Position") == 258 and sts.read(2, "Goal_Position") == 258
    assert scs.read(1, "Model_Number") == 1284 and sts.read(1, "Model_Number") == 777
    scservo_sdk.PacketHandler(1)  # someone else's stock handler flips scservo_sdk's module-wide byte order
    assert sts.read(2, "Goal_Position") == 258 and sts.ping(1) == 777
    errors = []

    def hammer(bus, model_number, n):
        try:
            for k in range(n):
                bus.sync_write(list(range(1, 7)), "Goal_Position", 300 + k)
                assert bus.sync_read(list(range(1, 7)), "Goal_Position").tolist() == [300 + k] * 6
                assert bus.ping(3) == model_number
        except Exception as e:  # noqa: BLE001 - reported below
            errors.append(e)

    threads = [threading.Thread(target=hammer, args=(sts, 777, 40)), threading.Thread(target=hammer, args=(scs, 1284, 40))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []


def test_a_late_feetech_reply_is_not_read_as_the_next_answer(pty_bus):
    sim, bus, _ = pty_bus("feetech-sts", "sts3215", "1-3")
    sim.faults.late, sim.faults.late_s = 1.0, 0.08
    with pytest.raises(NoReply):
        bus.read(1, "Present_Position")
    sim.faults.late = 0.0
    for _ in range(5):  # scservo_sdk's own clearPort would hand back the stale 2048 here
        assert bus.read(1, "Model_Number") == 777


def test_silent_feetech_servo_is_named_and_the_group_survives(pty_bus):
    sim, bus, _ = pty_bus("feetech-sts", "sts3215")
    sim.unplug(12)
    sim.unplug(13)
    with pytest.raises(NoReply, match="IDs 12, 13 of 20") as e:
        bus.sync_read(IDS, "Present_Position")
    assert e.value.ids == [12, 13] and len(e.value.partial) == 18
    sim.plug(12)
    sim.plug(13)
    assert len(bus.sync_read(IDS, "Present_Position")) == 20
    sim.faults.corrupt = 1.0  # every reply has a flipped byte: the checksum catches it, no value gets through
    with pytest.raises(NoReply):
        bus.sync_read(IDS, "Present_Position")
    sim.faults.corrupt = 0.0
    assert bus.sync_read(IDS, "Present_Position").tolist() == [2048] * 20


def test_feetech_eeprom_writes_survive_a_power_cycle(pty_bus):
    sim, bus, _ = pty_bus("feetech-sts", "sts3215", "1-2")
    bus.write(1, "Max_Position_Limit", 3000)
    bus.ph.write2ByteTxRx(bus.h, 2, 11, 3000)  # the bare SDK write, with the servo's Lock still set
    sim.unplug(1), sim.unplug(2), sim.plug(1), sim.plug(2)
    assert bus.read(1, "Max_Position_Limit") == 3000
    assert bus.read(2, "Max_Position_Limit") == 4095  # lost: why the driver unlocks around EEPROM writes
    assert bus.read(1, "Lock") == 1


def test_sts_homing_offset_is_subtracted_from_the_reading(pty_bus):
    # the feetech-sts row's homing_sign = -1 rests on this; calibration's seam placement needs it right
    sim, bus, clock = pty_bus("feetech-sts", "sts3215", "1")
    bus.write(1, "Homing_Offset", -300)
    settle(sim, clock)
    assert bus.read(1, "Homing_Offset") == -300 and bus.read(1, "Present_Position") == 2348


def test_ax12_protocol1_ping_group_read_write_and_refused_goal(pty_bus):
    sim, bus, clock = pty_bus("dynamixel1", "ax-12a", "1-6")
    ids = list(range(1, 7))
    assert [r["model"] for r in bus.scan(range(0, 8))] == ["ax-12a"] * 6
    sim.servo(4).move_by_hand(0.5)
    settle(sim, clock)
    pos = bus.sync_read(ids, "Present_Position")  # no Sync Read in Protocol 1.0: one read each
    assert pos[3] == 512 + round(0.5 * 1024 / math.radians(300)) and pos[0] == 512
    bus.sync_write(ids, "Goal_Position", [100, 200, 300, 400, 500, 600])
    assert bus.sync_read(ids, "Goal_Position").tolist() == [100, 200, 300, 400, 500, 600]
    bus.write(1, "CCW_Angle_Limit", 800)
    with pytest.raises(ServoError, match="ID 1 refused the write of Goal_Position.*CW/CCW_Angle_Limit"):
        bus.write(1, "Goal_Position", 900)
    sim.unplug(5)
    with pytest.raises(NoReply, match="ID 5 of 6") as e:
        bus.sync_read(ids, "Present_Position")
    assert sorted(e.value.partial) == [1, 2, 3, 4, 6]


def test_a_group_too_long_for_one_packet_is_refused_before_anything_is_sent():
    from drivers import BusError
    from drivers.sim import forget, register
    url = "sim://feetech-sts?name=long-group"
    sim = register(url, SimBus("feetech-sts", "sts3215", "1-100"))
    try:
        with open_bus(url, "feetech-sts") as bus:
            with pytest.raises(BusError, match=r"sync write of Goal_Position to 100 servos is a 308-byte packet, "
                                               r"over the 250 bytes scservo_sdk sends: split the group"):
                bus.sync_write(range(1, 101), "Goal_Position", 1000)
            assert sim.stats["packets"] == 0
            assert bus.sync_read(range(1, 81), "Present_Position").shape == (80,)   # 88 bytes: fine
            bus.sync_write(range(1, 81), "Goal_Position", 1000)                     # 248 bytes: fine
            assert sim.servo(80).get("Goal_Position") == 1000
    finally:
        forget(url)
