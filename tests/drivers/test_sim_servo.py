"""Simulated servos as a user of the bytes sees them: control-table rules, motion over (fake) time, alarms."""
import math
import struct

import pytest

from drivers import BusError
from drivers.codec import dynamixel1 as d1
from drivers.codec import dynamixel2 as dx
from drivers.codec import feetech as ft
from drivers.models import get_model
from drivers.sim import SimBus



def dx_talk(bus, pkt):
    """Send one packet, return the decoded status packets that came back."""
    bus.write(pkt)
    data = bus.read()
    frames, _, _ = dx.split(data)
    return [dx.decode_status(f) for f in frames]


def dx_read(bus, i, addr, n, signed=False):
    (st,) = dx_talk(bus, dx.read(i, addr, n))
    return int.from_bytes(st.params, "little", signed=signed)


def dx_write(bus, i, addr, value, n):
    return dx_talk(bus, dx.write(i, addr, int(value).to_bytes(n, "little", signed=value < 0)))


@pytest.fixture
def xbus(clock):
    return SimBus("dynamixel2", "xl430-w250", "1-3", clock=clock)


def test_ping_answers_model_number_and_unknown_ids_are_silent(xbus):
    (st,) = dx_talk(xbus, dx.ping(2))
    assert st.id == 2 and struct.unpack("<H", st.params[:2])[0] == 1060
    assert dx_talk(xbus, dx.ping(9)) == []
    assert sorted(s.id for s in dx_talk(xbus, dx.ping(dx.BROADCAST_ID))) == [1, 2, 3]


def test_eeprom_refused_with_torque_on_and_accepted_with_torque_off(xbus):
    dx_write(xbus, 1, 64, 1, 1)
    (st,) = dx_write(xbus, 1, 7, 9, 1)                      # ID is EEPROM
    assert st.error == dx.ERR_ACCESS
    assert dx_talk(xbus, dx.ping(9)) == []
    dx_write(xbus, 1, 64, 0, 1)
    (st,) = dx_write(xbus, 1, 7, 9, 1)
    assert st.error == 0 and st.id == 1                      # the reply still comes from the old ID
    assert [s.id for s in dx_talk(xbus, dx.ping(9))] == [9]
    assert dx_talk(xbus, dx.ping(1)) == []


def test_read_only_registers_refuse_writes(xbus):
    (st,) = dx_write(xbus, 1, 132, 100, 4)
    assert st.error == dx.ERR_ACCESS
    assert dx_read(xbus, 1, 132, 4) == 2048


def test_goal_is_ignored_with_torque_off_and_reached_with_torque_on(xbus, clock):
    dx_write(xbus, 1, 116, 3000, 4)
    clock.advance(1.0)
    assert dx_read(xbus, 1, 132, 4) == 2048
    dx_write(xbus, 1, 64, 1, 1)
    assert dx_read(xbus, 1, 116, 4) == 2048                  # torque on holds where it is
    dx_write(xbus, 1, 116, 3000, 4)
    clock.advance(0.02)
    mid = dx_read(xbus, 1, 132, 4)
    assert 2048 < mid < 3000
    clock.advance(1.0)
    assert dx_read(xbus, 1, 132, 4) == 3000
    assert dx_read(xbus, 1, 128, 4) == 0 and dx_read(xbus, 1, 122, 1) == 0   # stopped, not moving


def test_profile_velocity_sets_cruise_speed(xbus, clock):
    dx_write(xbus, 2, 64, 1, 1)
    dx_write(xbus, 2, 112, 50, 4)                            # 50 * 0.229 rpm
    dx_write(xbus, 2, 116, 4000, 4)
    clock.advance(0.5)
    speed = 50 * 0.229 * 2 * math.pi / 60 * 4096 / (2 * math.pi)   # ticks/s
    assert dx_read(xbus, 2, 132, 4) == pytest.approx(2048 + 0.5 * speed, abs=3)
    assert dx_read(xbus, 2, 128, 4) == 50


def test_profile_acceleration_ramps_the_speed(xbus, clock):
    dx_write(xbus, 1, 64, 1, 1)
    dx_write(xbus, 1, 108, 20, 4)                            # 20 * 214.577 rev/min^2
    dx_write(xbus, 1, 112, 200, 4)
    dx_write(xbus, 1, 116, 4000, 4)
    clock.advance(0.1)
    accel = 20 * 214.577 / 3600 * 4096                       # ticks/s^2
    assert dx_read(xbus, 1, 132, 4) == pytest.approx(2048 + 0.5 * accel * 0.1 ** 2, abs=3)


def test_torque_off_follows_the_hand_and_reports_velocity(xbus, clock):
    s = xbus.servo(3)
    s.move_by_hand(0.5)
    clock.advance(0.1)
    assert dx_read(xbus, 3, 132, 4) == round(2048 + 0.5 * 4096 / (2 * math.pi))
    s.move_by_hand(0.4)
    clock.advance(0.1)
    vel = dx_read(xbus, 3, 128, 4, signed=True)              # two's complement: moving back
    assert vel == round(-0.1 / 0.1 / (0.229 * 2 * math.pi / 60))


def test_homing_offset_and_reverse_drive_mode(xbus, clock):
    dx_write(xbus, 1, 20, -1024, 4)
    clock.advance(0.01)
    assert dx_read(xbus, 1, 132, 4) == 1024
    dx_write(xbus, 1, 10, 1, 1)                              # reverse
    xbus.servo(1).move_by_hand(0.1)
    clock.advance(0.01)
    raw = 2048 + 0.1 * 4096 / (2 * math.pi)
    assert dx_read(xbus, 1, 132, 4) == round(2048 - (raw - 2048) - 1024)


def test_goal_outside_position_limits_is_a_data_limit_error(xbus, clock):
    dx_write(xbus, 1, 48, 3000, 4)
    dx_write(xbus, 1, 52, 1000, 4)
    dx_write(xbus, 1, 64, 1, 1)
    (st,) = dx_write(xbus, 1, 116, 3500, 4)
    assert st.error == dx.ERR_DATA_LIMIT
    clock.advance(1.0)
    assert dx_read(xbus, 1, 132, 4) == 2048


def test_status_return_level(xbus):
    dx_write(xbus, 1, 68, 1, 1)
    assert dx_write(xbus, 1, 65, 1, 1) == []                 # writes answered no more
    assert len(dx_talk(xbus, dx.read(1, 65, 1))) == 1
    dx_write(xbus, 1, 68, 0, 1)
    assert dx_talk(xbus, dx.read(1, 65, 1)) == []
    assert len(dx_talk(xbus, dx.ping(1))) == 1               # ping is always answered


def test_reg_write_waits_for_action(xbus, clock):
    dx_write(xbus, 1, 64, 1, 1)
    dx_talk(xbus, dx.reg_write(1, 116, (2500).to_bytes(4, "little")))
    assert dx_read(xbus, 1, 69, 1) == 1
    clock.advance(1.0)
    assert dx_read(xbus, 1, 132, 4) == 2048
    dx_talk(xbus, dx.action())
    clock.advance(1.0)
    assert dx_read(xbus, 1, 132, 4) == 2500 and dx_read(xbus, 1, 69, 1) == 0


def test_sync_and_bulk_read_write(xbus, clock):
    for i in (1, 2, 3):
        dx_write(xbus, i, 64, 1, 1)
    dx_talk(xbus, dx.sync_write(116, 4, {i: (2048 + 100 * i).to_bytes(4, "little") for i in (1, 2, 3)}))
    clock.advance(1.0)
    got = dx_talk(xbus, dx.sync_read(132, 4, [3, 1, 2]))
    assert [(s.id, int.from_bytes(s.params, "little")) for s in got] == [(3, 2348), (1, 2148), (2, 2248)]
    dx_talk(xbus, dx.bulk_write([(1, 65, b"\x01"), (2, 116, (2000).to_bytes(4, "little"))]))
    clock.advance(1.0)
    got = dx_talk(xbus, dx.bulk_read([(1, 65, 1), (2, 132, 4)]))
    assert [(s.id, s.params) for s in got] == [(1, b"\x01"), (2, (2000).to_bytes(4, "little"))]
    xbus.write(dx.sync_read(132, 4, [1, 2, 3], fast=True))
    fast = dx.decode_fast_status(xbus.read(), [4, 4, 4])
    assert [int.from_bytes(s.params, "little") for s in fast] == [2148, 2000, 2348]


def test_stuffed_values_survive_both_directions(xbus):
    value = bytes.fromhex("FF FF FD 00")
    dx_talk(xbus, dx.write(1, 104, value))                   # Goal Velocity accepts any 32-bit value
    (st,) = dx_talk(xbus, dx.read(1, 104, 4))
    assert st.params == value


def test_reboot_restores_ram_and_keeps_eeprom(xbus):
    dx_write(xbus, 1, 9, 0, 1)                               # EEPROM: return delay
    dx_write(xbus, 1, 64, 1, 1)
    dx_write(xbus, 1, 65, 1, 1)
    dx_talk(xbus, dx.reboot(1))
    assert dx_read(xbus, 1, 64, 1) == 0 and dx_read(xbus, 1, 65, 1) == 0 and dx_read(xbus, 1, 9, 1) == 0


def test_overload_sets_the_alarm_and_drops_torque_until_reboot(xbus, clock):
    s = xbus.servo(1)
    dx_write(xbus, 1, 64, 1, 1)
    s.external_torque = 2.0 * s.model.stall_torque
    for _ in range(30):
        clock.advance(0.05)
        xbus.step()
    (st,) = dx_talk(xbus, dx.read(1, 70, 1))
    assert st.params[0] & 0x20 and st.error & dx.ALERT
    assert dx_read(xbus, 1, 64, 1) == 0
    dx_write(xbus, 1, 64, 1, 1)
    assert dx_read(xbus, 1, 64, 1) == 0                      # refuses torque while tripped
    s.external_torque = 0.0
    dx_talk(xbus, dx.reboot(1))
    (st,) = dx_talk(xbus, dx.read(1, 70, 1))
    assert st.params[0] == 0 and st.error == 0


def test_sustained_load_heats_until_the_overheat_alarm(xbus, clock):
    s = xbus.servo(2)
    dx_write(xbus, 2, 64, 1, 1)
    s.external_torque = 0.9 * s.model.stall_torque           # below stall: no overload alarm
    temps = []
    for _ in range(40):
        clock.advance(5.0)
        xbus.step()
        temps.append(dx_read(xbus, 2, 146, 1))
    assert temps[0] < temps[5] < 72
    assert dx_read(xbus, 2, 70, 1) == 0x04                   # overheating only
    assert dx_read(xbus, 2, 64, 1) == 0
    assert max(temps) >= 72


def test_voltage_sag_is_reported_and_alarmed(xbus, clock):
    dx_write(xbus, 1, 64, 1, 1)
    xbus.faults.sag = 6.5
    clock.advance(0.01)
    assert dx_read(xbus, 1, 144, 2) == 55                    # 5.5 V in 0.1 V units
    (st,) = dx_talk(xbus, dx.read(1, 70, 1))
    assert st.params[0] == 0x01 and st.error & dx.ALERT
    assert dx_read(xbus, 1, 64, 1) == 1                      # Shutdown 52 leaves out the voltage bit: torque stays


def test_sagging_supply_slows_the_servo(clock):
    speeds = []
    for sag in (0.0, 6.0):
        bus = SimBus("dynamixel2", "xm430-w350", "1", clock=clock)
        bus.faults.sag = sag
        dx_write(bus, 1, 64, 1, 1)
        dx_write(bus, 1, 116, 4000, 4)
        clock.advance(0.2)
        speeds.append(dx_read(bus, 1, 128, 4))
    assert speeds[1] == pytest.approx(speeds[0] / 2, rel=0.05)


def test_feetech_lock_keeps_eeprom_only_when_unlocked(clock):
    bus = SimBus("feetech-sts", "sts3215", "1-2", clock=clock)

    def talk(pkt):
        bus.write(pkt)
        return [ft.decode_status(f) for f in ft.split(bus.read())[0]]

    talk(ft.write(1, 5, b"\x07"))                            # Lock is 1: takes effect, not saved
    assert [s.id for s in talk(ft.ping(7))] == [7]
    bus.unplug(7)
    bus.plug(7)
    assert [s.id for s in talk(ft.ping(1))] == [1]           # power cycle: the unsaved ID is gone
    talk(ft.write(1, 55, b"\x00"))                           # unlock
    talk(ft.write(1, 5, b"\x07"))
    talk(ft.write(7, 55, b"\x01"))
    bus.unplug(7)
    bus.plug(7)
    assert [s.id for s in talk(ft.ping(7))] == [7]


def test_feetech_sign_magnitude_and_homing(clock):
    bus = SimBus("feetech-sts", "sts3215", "1", clock=clock)

    def read(addr, n):
        bus.write(ft.read(1, addr, n))
        (st,) = [ft.decode_status(f) for f in ft.split(bus.read())[0]]
        return int.from_bytes(st.params, "little")

    bus.write(ft.write(1, 31, (100 | 1 << 11).to_bytes(2, "little")))    # homing offset -100, sign bit 11
    assert [ft.decode_status(f).error for f in ft.split(bus.read())[0]] == [0]
    clock.advance(0.01)
    assert read(56, 2) == 2148                               # present = actual - offset
    s = bus.servo(1)
    s.move_by_hand(-0.1)
    clock.advance(0.1)
    vel = read(58, 2)
    assert vel & 0x8000 and (vel & 0x7FFF) == round(0.1 / 0.1 * 4096 / (2 * math.pi))


def test_scs_is_big_endian(clock):
    bus = SimBus("feetech-scs", "scs0009", "1", clock=clock)
    bus.write(ft.read(1, 3, 2))
    (st,) = [ft.decode_status(f) for f in ft.split(bus.read())[0]]
    assert int.from_bytes(st.params, "big") == get_model("scs0009").model_number


def test_dynamixel1_errors_and_angle_limits(clock):
    bus = SimBus("dynamixel1", "ax-12a", "1", clock=clock)

    def talk(pkt):
        bus.write(pkt)
        return [d1.decode_status(f) for f in d1.split(bus.read())[0]]

    (st,) = talk(d1.write(1, 30, (1500).to_bytes(2, "little")))
    assert st.error & d1.ERR_ANGLE
    (st,) = talk(d1.encode_instruction(1, 0x55))
    assert st.error & d1.ERR_INSTRUCTION
    talk(d1.write(1, 24, b"\x01"))
    talk(d1.write(1, 30, (800).to_bytes(2, "little")))
    clock.advance(2.0)
    (st,) = talk(d1.read(1, 36, 2))
    assert int.from_bytes(st.params, "little") == 800


def test_bad_bus_arguments_are_one_line_errors():
    with pytest.raises(BusError, match="unknown servo model 'xl999'"):
        SimBus("dynamixel2", "xl999", "1")
    with pytest.raises(BusError, match="speaks feetech-sts, not dynamixel2"):
        SimBus("dynamixel2", "sts3215", "1")
    with pytest.raises(BusError, match="bad servo ID list"):
        SimBus("dynamixel2", "xl430-w250", "1-x")
    with pytest.raises(BusError, match="IDs must be 0..252"):
        SimBus("dynamixel2", "xl430-w250", "250-260")


def test_velocity_mode_spins_at_goal_velocity(xbus, clock):
    dx_write(xbus, 1, 11, 1, 1)                              # Operating Mode 1: velocity control
    dx_write(xbus, 1, 64, 1, 1)
    dx_write(xbus, 1, 104, -100, 4)                          # -100 x 0.229 rpm
    clock.advance(0.5)
    assert dx_read(xbus, 1, 128, 4, signed=True) == -100
    ticks = 100 * 0.229 / 60 * 4096 * 0.5
    assert dx_read(xbus, 1, 132, 4, signed=True) == pytest.approx(2048 - ticks, abs=2)


def test_ax_wheel_mode_turns_with_sign_magnitude_speed(clock):
    bus = SimBus("dynamixel1", "ax-12a", "1", clock=clock)
    for pkt in (d1.write(1, 6, bytes(4)), d1.write(1, 24, b"\x01"), d1.write(1, 32, (200).to_bytes(2, "little"))):
        bus.write(pkt)
    clock.advance(0.2)
    bus.write(d1.read(1, 38, 2))
    speed = int.from_bytes(d1.decode_status(d1.split(bus.read())[0][-1]).params, "little")
    assert speed == 200                                      # CCW: sign bit 10 clear
    bus.write(d1.write(1, 32, (200 | 1 << 10).to_bytes(2, "little")))   # CW
    clock.advance(0.2)
    bus.write(d1.read(1, 38, 2))
    speed = int.from_bytes(d1.decode_status(d1.split(bus.read())[0][-1]).params, "little")
    assert speed == 200 | 1 << 10


def test_factory_reset_options(xbus):
    for i in (1, 2):
        dx_write(xbus, i, 9, 0, 1)                           # return delay 0
        dx_write(xbus, i, 7, 10 + i, 1)                      # IDs 11, 12
    (st,) = dx_talk(xbus, dx.factory_reset(11, 0x02))        # everything but ID and baud
    assert st.error == 0
    assert dx_read(xbus, 11, 9, 1) == 250
    dx_talk(xbus, dx.factory_reset(12, 0xFF))                # everything: back to ID 1 at 57600 baud
    assert dx_talk(xbus, dx.ping(12)) == []
    assert [s.baud for s in xbus.listeners(1)] == [57600]
    xbus.set_host_baud(1_000_000)                            # a host at the bus's speed no longer hears it
    assert xbus.listeners(1) == [] and len(xbus.listeners(11)) == 1


def test_mixed_models_on_one_bus_must_share_the_protocol(xbus):
    s = xbus.add_servo(7, "xm430-w350")
    (st,) = dx_talk(xbus, dx.ping(7))
    assert struct.unpack("<H", st.params[:2])[0] == 1020 and s.model.name == "xm430-w350"
    with pytest.raises(BusError, match="cannot join this bus"):
        xbus.add_servo(8, "sts3215")


def test_feetech_goal_speed_and_acceleration(clock):
    bus = SimBus("feetech-sts", "sts3215", "1", clock=clock)
    for pkt in (ft.write(1, 40, b"\x01"), ft.write(1, 46, (500).to_bytes(2, "little")),     # 500 steps/s
                ft.write(1, 41, b"\x0a"),                                                     # 10 x 100 steps/s^2
                ft.write(1, 42, (3500).to_bytes(2, "little"))):
        bus.write(pkt)
    clock.advance(0.25)                                      # accelerating: 1000 steps/s^2 for 0.25 s
    bus.write(ft.read(1, 56, 2))
    frames = ft.split(bus.read())[0]
    assert int.from_bytes(ft.decode_status(frames[-1]).params, "little") == pytest.approx(
        2048 + 0.5 * 1000 * 0.25 ** 2, abs=3)
    clock.advance(1.0)                                       # reached 500 steps/s at 0.5 s, then cruising
    bus.write(ft.read(1, 56, 4))
    (st,) = [ft.decode_status(f) for f in ft.split(bus.read())[0]]
    pos, speed = int.from_bytes(st.params[:2], "little"), int.from_bytes(st.params[2:], "little")
    assert speed == 500
    assert pos == pytest.approx(2048 + 0.5 * 1000 * 0.5 ** 2 + 500 * 0.75, abs=3)


@pytest.mark.parametrize("protocol, model, codec, torque_addr", [("feetech-sts", "sts3215", ft, 40),
                                                                 ("dynamixel1", "ax-12a", d1, 24)])
def test_overload_trips_feetech_and_ax_too(clock, protocol, model, codec, torque_addr):
    bus = SimBus(protocol, model, "1", clock=clock)
    bus.write(codec.write(1, torque_addr, b"\x01"))
    bus.read()
    s = bus.servo(1)
    s.external_torque = -1.5 * s.model.stall_torque
    for _ in range(30):
        clock.advance(0.05)
        bus.step()
    bus.write(codec.read(1, torque_addr, 1))
    (st,) = [codec.decode_status(f) for f in codec.split(bus.read())[0]]
    assert st.error & 0x20 and st.params == b"\x00"          # overload bit in the status byte; torque dropped
