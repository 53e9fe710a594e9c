"""A servo power-cycled mid-run (by a test, or the ``repower`` fault) comes back torque-off with RAM at its
defaults and EEPROM kept; every servo keeps the goals it took with its clock's time; servos move at the speed
their registers set (X Profile_Velocity, STS Goal_Velocity)."""
import pytest

import drivers.sim as sim
from drivers import ServoError, open_bus
from drivers.sim import SimBus


@pytest.fixture
def x_bus(clock):
    url = "sim://dynamixel2?name=power"
    simbus = sim.register(url, SimBus("dynamixel2", "xl430-w250", "1-3", clock=clock))
    with open_bus(url, "dynamixel2") as bus:
        yield simbus, bus
    sim.forget(url)


def test_a_power_cycled_servo_comes_back_torque_off_with_its_eeprom(x_bus):
    simbus, bus = x_bus
    bus.write(3, "Homing_Offset", 300)                 # EEPROM, torque off
    bus.write(3, "Max_Position_Limit", 3500)
    bus.torque([1, 2, 3], True)
    bus.write(3, "Bus_Watchdog", 10)
    bus.write(3, "LED", 1)
    simbus.servo(3).power_cycle()
    assert bus.read(3, "Torque_Enable") == 0 and bus.read(3, "Bus_Watchdog") == 0 and bus.read(3, "LED") == 0
    assert bus.read(3, "Homing_Offset") == 300 and bus.read(3, "Max_Position_Limit") == 3500
    assert bus.sync_read([1, 2], "Torque_Enable").tolist() == [1, 1]   # only that one lost power


def test_the_repower_fault_power_cycles_a_servo_it_reaches(x_bus):
    simbus, bus = x_bus
    bus.torque([1, 2, 3], True)
    simbus.faults.repower = 1.0
    bus.read(2, "Present_Position")                    # servo 2 browns out as this packet reaches it
    simbus.faults.repower = 0.0
    assert bus.sync_read([1, 2, 3], "Torque_Enable").tolist() == [1, 0, 1]
    assert simbus.stats["repowered"] == 1
    assert sim.Faults.parse("repower=0.01").repower == 0.01


def test_goal_history_has_every_goal_taken_with_the_servos_time(x_bus, clock):
    simbus, bus = x_bus
    bus.torque([1, 2, 3], True)
    for k in range(5):
        bus.sync_write([1, 2, 3], "Goal_Position", [2048 + 10 * k] * 3)
        clock.advance(0.01)
    assert [g for _, g in simbus.servo(2).goal_history] == [2048, 2058, 2068, 2078, 2088]
    assert [t for t, _ in simbus.servo(2).goal_history] == pytest.approx([0.0, 0.01, 0.02, 0.03, 0.04])
    with pytest.raises(ServoError, match="data limit error"):
        bus.write(1, "Goal_Position", 4096)            # outside the position limits: refused, not recorded
    assert len(simbus.servo(1).goal_history) == 5


@pytest.mark.parametrize("protocol, model, speed_reg, units, ticks_per_s", [
    ("dynamixel2", "xl430-w250", "Profile_Velocity", 40, 40 * 0.229 / 60 * 4096),   # 0.229 rpm a unit
    ("feetech-sts", "sts3215", "Goal_Velocity", 200, 200.0),                        # steps/s
])
def test_servos_move_at_the_speed_their_registers_set(clock, protocol, model, speed_reg, units, ticks_per_s):
    simbus = SimBus(protocol, model, "1", clock=clock)
    url = f"sim://{protocol}?name=speed"
    sim.register(url, simbus)
    try:
        with open_bus(url, protocol) as bus:
            bus.write(1, speed_reg, units)
            bus.write(1, "Torque_Enable", 1)
            bus.write(1, "Goal_Position", 3500)
            clock.advance(1.0)
            moved = bus.read(1, "Present_Position") - 2048
    finally:
        sim.forget(url)
    assert moved == pytest.approx(ticks_per_s, rel=0.02)
