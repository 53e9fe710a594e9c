"""The real dynamixel_sdk, driven by drivers.dynamixel, against 20 simulated XL430s behind a pseudo-terminal."""
import math
import threading

import numpy as np
import pytest

from drivers import BusError
from drivers import NoReply, ServoError, open_bus
from drivers.sim import PtyEndpoint, SimBus

TICKS_PER_RAD = 4096 / (2 * math.pi)
IDS = list(range(1, 21))


class FakeClock:
    """The servos' physics clock: a test moves time on instead of sleeping."""

    def __init__(self):
        self.t = 1000.0

    def __call__(self):
        return self.t


@pytest.fixture
def rig():
    """(sim bus, driver bus, clock): 20 XL430s on a pty, opened by path like a USB adapter."""
    clock = FakeClock()
    sim = SimBus("dynamixel2", "xl430-w250", "1-20", clock=clock)
    ep = PtyEndpoint(sim).start()
    bus = open_bus(ep.path, "dynamixel2", 1_000_000)
    yield sim, bus, clock
    bus.close()
    ep.stop()


def settle(sim, clock, dt=0.01):
    clock.t += dt
    sim.step()


def test_scan_finds_the_20_servos_with_model(rig):
    sim, bus, _ = rig
    rows = bus.scan()  # all 253 IDs: one broadcast ping, then the 20 that answered one by one
    assert [r["id"] for r in rows] == IDS
    assert {r["model"] for r in rows} == {"xl430-w250"} and {r["model_number"] for r in rows} == {1060}
    assert bus.ping(5) == 1060 and bus.ping(21) is None
    assert bus.scan(range(17, 24)) == rows[-4:]  # a few IDs: pinged one at a time


def test_read_and_write_by_register_name(rig):
    sim, bus, _ = rig
    bus.write(4, "LED", 1)
    assert sim.servo(4).get("LED") == 1 and bus.read(4, "LED") == 1
    bus.write(4, "Profile_Velocity", 123456)
    assert bus.read(4, "Profile_Velocity") == 123456
    with pytest.raises(BusError, match="no register 'Goal_Pos'.*Goal_Position"):
        bus.read(4, "Goal_Pos")
    with pytest.raises(BusError, match="read-only"):
        bus.write(4, "Present_Position", 10)
    with pytest.raises(BusError, match="LED of ID 4: value 300 is outside 0..255"):
        bus.write(4, "LED", 300)
    assert sim.servo(4).get("LED") == 1  # the refused write never reached the servo
    with pytest.raises(BusError, match="ID 2 is listed twice"):
        bus.sync_read((1, 2, 2), "Present_Position")
    with pytest.raises(BusError, match="servo IDs are 0..252, got 300"):
        bus.sync_write([1, 300], "LED", 0)


def test_sync_read_of_20_servos_reports_each_hand_position(rig):
    sim, bus, clock = rig
    angles = np.linspace(-1.2, 1.3, 20)
    for i, a in zip(IDS, angles):
        sim.servo(i).move_by_hand(float(a))
    settle(sim, clock)
    got = bus.sync_read(IDS, "Present_Position")
    assert got.shape == (20,)
    assert np.abs(got - (2048 + angles * TICKS_PER_RAD)).max() <= 1
    # a signed register comes back signed: turning a joint by hand reads as negative velocity on the way back
    assert bus.sync_read(IDS, "Present_Velocity").dtype == np.int64


def test_sync_write_of_20_servos_sets_each_goal(rig):
    sim, bus, _ = rig
    goals = np.arange(1500, 3500, 100)
    bus.sync_write(IDS, "Goal_Position", goals)
    bus.ping(1)  # a sync write has no reply: one round trip makes sure the simulator has taken it in
    assert [sim.servo(i).get("Goal_Position") for i in IDS] == goals.tolist()
    assert bus.sync_read(IDS, "Goal_Position").tolist() == goals.tolist()
    bus.sync_write(IDS, "Goal_Velocity", -50)  # one value for all, signed
    bus.ping(1)
    assert {sim.servo(i).get("Goal_Velocity") for i in IDS} == {-50}


def test_eeprom_write_is_refused_with_torque_on(rig):
    sim, bus, _ = rig
    bus.torque([3], True)
    with pytest.raises(ServoError, match=r"ID 3 refused .*Operating_Mode is in EEPROM.*Torque_Enable 0"):
        bus.write(3, "Operating_Mode", 4)
    assert sim.servo(3).get("Operating_Mode") == 3
    bus.torque([3], False)
    bus.write(3, "Operating_Mode", 4)
    assert bus.read(3, "Operating_Mode") == 4


def test_torque_off_servo_ignores_goals_and_follows_the_hand(rig):
    sim, bus, clock = rig
    start = bus.read(2, "Present_Position")
    bus.write(2, "Goal_Position", start + 800)
    settle(sim, clock, 0.5)
    assert abs(bus.read(2, "Present_Position") - start) <= 1
    sim.servo(2).move_by_hand(0.7)
    settle(sim, clock, 0.5)
    assert abs(bus.read(2, "Present_Position") - (2048 + 0.7 * TICKS_PER_RAD)) <= 1


def test_torque_on_servo_moves_toward_its_goal_over_time(rig):
    sim, bus, clock = rig
    bus.torque(IDS, True)
    goal = 2048 + int(0.8 * TICKS_PER_RAD)
    bus.sync_write(IDS, "Goal_Position", goal)
    distance = []
    for _ in range(40):
        settle(sim, clock, 0.02)
        distance.append(np.abs(goal - bus.sync_read(IDS, "Present_Position")).max())
    assert distance[0] > 50  # it takes time: not there after 20 ms
    assert all(b <= a for a, b in zip(distance, distance[1:]))  # always closing in
    assert distance[-1] <= 2
    bus.torque(IDS, False)
    bus.ping(1)
    assert not any(sim.servo(i).torque for i in IDS)


def test_bulk_read_gets_a_different_register_from_each_servo(rig):
    sim, bus, _ = rig
    bus.write(6, "LED", 1)
    assert bus.bulk_read([(1, "Model_Number"), (6, "LED"), (9, "Present_Position")]) == [1060, 1, 2048]


def test_unplugged_servo_is_named_and_the_others_still_read(rig):
    sim, bus, _ = rig
    sim.unplug(7)
    with pytest.raises(NoReply, match=r"no status packet from ID 7 of 20 in the sync read of Present_Position") as e:
        bus.sync_read(IDS, "Present_Position")
    assert e.value.ids == [7]
    assert sorted(e.value.partial) == [i for i in IDS if i != 7] and set(e.value.partial.values()) == {2048}
    with pytest.raises(NoReply, match=r"no status packet from ID 7 .*check the servo's power and cable"):
        bus.read(7, "Present_Position")
    sim.plug(7)
    assert bus.sync_read(IDS, "Present_Position").tolist() == [2048] * 20  # the bus survived


def test_dropped_and_garbled_replies_fail_one_call_not_the_bus(rig):
    sim, bus, _ = rig
    sim.faults.drop = 1.0
    with pytest.raises(NoReply) as e:
        bus.sync_read(IDS, "Present_Position")
    assert e.value.ids == IDS
    sim.faults.drop = 0.0
    sim.faults.corrupt = 1.0
    with pytest.raises(NoReply):
        bus.read(1, "Present_Position")
    sim.faults.corrupt = 0.0
    assert bus.read(1, "Model_Number") == 1060
    assert bus.sync_read(IDS, "Present_Position").tolist() == [2048] * 20


def test_a_late_reply_is_never_taken_for_the_next_answer(rig):
    sim, bus, _ = rig
    sim.faults.late, sim.faults.late_s = 1.0, 0.08  # arrives after the driver gave up waiting
    with pytest.raises(NoReply):
        bus.read(1, "Present_Position")
    sim.faults.late = 0.0
    for _ in range(5):  # the stale 2048 must not come back as the model number
        assert bus.read(1, "Model_Number") == 1060


def test_duplicate_ids_are_reported_as_such(rig):
    sim, bus, _ = rig
    sim.add_servo(3)
    with pytest.raises(NoReply, match="two servos may share ID 3"):
        bus.ping(3)
    assert bus.ping(4) == 1060
    assert [r["id"] for r in bus.scan(range(1, 6))] == [1, 2, 4, 5]  # the scan goes on past it ...
    assert len(bus.scan_problems) == 1 and "ID 3" in bus.scan_problems[0]  # ... and says what it saw


def test_second_opener_of_a_port_is_told_it_is_busy(rig):
    sim, bus, _ = rig
    with pytest.raises(BusError, match=r"port .* is busy: another program"):
        open_bus(bus.port, "dynamixel2")
    assert bus.ping(1) == 1060


def test_missing_port_and_bad_arguments_say_what_to_check(tmp_path):
    with pytest.raises(BusError, match=r"no such port /nonexistent/ttyUSB0: is the adapter plugged in"):
        open_bus("/nonexistent/ttyUSB0", "dynamixel2")
    with pytest.raises(BusError, match="unknown protocol 'dynamixel3'"):
        open_bus("/dev/null", "dynamixel3")
    with pytest.raises(BusError, match="123 baud is not a rate dynamixel_sdk supports"):
        open_bus("sim://dynamixel2?model=xl430-w250&ids=1&name=badbaud", "dynamixel2", 123)


def test_permission_error_names_the_dialout_group(monkeypatch):
    import errno

    import serial

    def refuse(*a, **k):
        raise serial.SerialException(errno.EACCES, "could not open port /dev/ttyUSB0: [Errno 13] Permission denied")

    monkeypatch.setattr(serial, "Serial", refuse)
    with pytest.raises(BusError, match=r"no permission to open /dev/ttyUSB0: add yourself to the 'dialout' group"):
        open_bus("/dev/ttyUSB0", "dynamixel2")


def test_threads_sharing_one_bus_get_their_own_answers(rig):
    sim, bus, _ = rig
    for i in IDS:
        sim.servo(i).move_by_hand(0.01 * i)
    sim.step(sim.clock() + 1)
    want = bus.sync_read(IDS, "Present_Position").tolist()
    errors = []

    def reader():
        try:
            for _ in range(60):
                assert bus.sync_read(IDS, "Present_Position").tolist() == want
        except Exception as e:  # noqa: BLE001 - reported below
            errors.append(e)

    def pinger():
        try:
            for _ in range(60):
                assert bus.read(5, "Model_Number") == 1060
        except Exception as e:  # noqa: BLE001
            errors.append(e)

    threads = [threading.Thread(target=f) for f in (reader, pinger, reader)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []


def test_closed_bus_refuses_politely(rig):
    sim, bus, _ = rig
    bus.close()
    with pytest.raises(BusError, match="is closed"):
        bus.ping(1)


def test_in_process_url_bus_is_the_same_driver():
    from drivers.sim import bus_for_url, forget
    url = "sim://dynamixel2?model=xm430-w350&ids=1-3&name=test-url"
    forget(url)
    with open_bus(url, "dynamixel2") as bus:
        assert [r["model"] for r in bus.scan(range(0, 5))] == ["xm430-w350"] * 3
        bus_for_url(url).servo(2).move_by_hand(-0.5)
        bus_for_url(url).step(bus_for_url(url).clock() + 1)
        assert abs(bus.read(2, "Present_Position") - (2048 - 0.5 * TICKS_PER_RAD)) <= 1
    forget(url)


def test_values_that_need_byte_stuffing_cross_the_wire_intact(rig):
    # 0xFDFFFF00 goes out as 00 FF FF FD: inside a packet that is a header, so the wire carries FF FF FD FD
    sim, bus, _ = rig
    bus.sync_write([1, 2], "Profile_Velocity", [0xFDFFFF00, 5])
    bus.ping(1)
    assert sim.servo(1).get("Profile_Velocity") == 0xFDFFFF00 and sim.servo(2).get("Profile_Velocity") == 5
    bus.write(3, "Profile_Velocity", 0xFDFFFF00)
    assert bus.sync_read([1, 2, 3, 4], "Profile_Velocity").tolist() == [0xFDFFFF00, 5, 0xFDFFFF00, 0]
