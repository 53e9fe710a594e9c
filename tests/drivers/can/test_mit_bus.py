import pytest

from drivers.can import CanError, Command, MitBus
from drivers.can.sim import SimMitBus
from drivers.errors import BusError

IDS = range(1, 4)
MODEL = "damiao-dm4310"


@pytest.fixture
def rig(channel, clock):
    sim = SimMitBus("virtual", channel, MODEL, IDS, clock=clock).start()
    bus = MitBus({i: MODEL for i in IDS}, channel=channel, timeout=0.5)
    yield sim, bus
    bus.close()
    sim.close()


def settle(bus, clock, cmd, seconds=1.0, dt=0.005):
    replies = {}
    for _ in range(int(seconds / dt)):
        clock.advance(dt)
        replies = bus.command({i: cmd for i in IDS})
    return replies


def test_enable_command_read_disable(rig, clock):
    sim, bus = rig
    replies = bus.enable()
    assert sorted(replies) == list(IDS) and all(r.err == 1 for r in replies.values())     # 1 = enabled
    replies = settle(bus, clock, Command(p=0.8, kp=30.0, kd=1.0))
    for i in IDS:
        assert replies[i].p == pytest.approx(0.8, abs=0.01)
        assert sim.motors[i].position == pytest.approx(0.8, abs=0.01)
    off = bus.disable()
    assert all(r.err == 0 for r in off.values())
    before = [m.position for m in sim.motors.values()]
    clock.advance(1.0)
    assert bus.command({i: Command(p=-0.8, kp=30.0, kd=1.0) for i in IDS}, timeout=0.05) == {}   # disabled: silent
    assert [m.position for m in sim.motors.values()] == pytest.approx(before, abs=1e-3)


def test_no_motion_and_no_reply_before_enable(rig, clock):
    sim, bus = rig
    clock.advance(0.5)
    assert bus.command({1: Command(p=1.0, kp=50.0, kd=1.0)}, timeout=0.05) == {}
    clock.advance(0.5)
    sim.step()
    assert sim.motors[1].position == 0.0


def test_set_zero_moves_the_reading_not_the_shaft(rig, clock):
    sim, bus = rig
    bus.enable([1])
    for _ in range(200):
        clock.advance(0.005)
        bus.command({1: Command(p=0.5, kp=30.0, kd=1.0)})
    bus.disable([1])
    shaft = sim.motors[1].shaft
    zeroed = bus.set_zero([1])
    assert zeroed[1].p == pytest.approx(0.0, abs=1e-3)
    assert sim.motors[1].shaft == shaft


def test_out_of_range_command_is_clamped_and_reported(rig, clock):
    sim, bus = rig
    bus.enable([1])
    bus.command({1: Command(p=0.0, kp=900.0, kd=1.0, t=25.0)})
    assert any("kp 900" in line and "clamped to 500" in line for line in bus.clamped)
    assert any("t 25" in line and "clamped to 10" in line for line in bus.clamped)
    assert sim.motors[1].cmd.t == pytest.approx(10.0, abs=0.01)     # the edge, not a wrapped -10
    assert sim.motors[1].cmd.kp == pytest.approx(500.0, abs=0.2)


def test_over_temperature_and_over_current_codes(rig, clock):
    sim, bus = rig
    bus.enable([1, 2])
    # motor 1 holds 9.5 N*m against a load near its peak (its winding is already hot); motor 2 is stalled against
    # more than its peak torque
    sim.motors[1].t_rotor = 99.8
    sim.motors[1].external_torque = -9.5
    sim.motors[2].external_torque = -30.0
    cmds = {1: Command(t=9.5), 2: Command(p=1.0, kp=500.0, kd=1.0)}
    for _ in range(400):
        clock.advance(0.005)
        replies = bus.command(cmds)
        cmds = {i: c for i, c in cmds.items() if not bus.motors[i].is_fault(replies[i].err)}
        if not cmds:
            break
    r1 = bus.disable([1])[1]
    r2 = bus.disable([2])[2]
    row = bus.motors[1]
    assert row.describe(r1.err) == "over-temp" and row.is_fault(r1.err)
    assert row.describe(r2.err) == "over-current"
    assert bus.enable([1])[1].err == row.codes["over_temp"]        # latched: motor mode refused
    sim.motors[1].t_rotor = 40.0
    assert bus.clear_errors([1])[1].err == 0
    assert bus.enable([1])[1].err == 1


def test_faults_dropped_replies_error_frames_and_a_silent_motor(channel, clock):
    with SimMitBus("virtual", channel, MODEL, IDS, clock=clock, faults="drop=0.5,seed=3") as sim, \
            MitBus({i: MODEL for i in IDS}, channel=channel, timeout=0.05) as bus:
        got = [len(bus.disable()) for _ in range(20)]
        assert min(got) < 3 and max(got) > 0 and sim.stats["dropped"] > 0
        sim.faults.drop = 0.0
        sim.bus_errors(5)
        assert len(bus.disable()) == 3 and bus.stats["bus_errors"] == 5
        sim.silence(2)
        assert sorted(bus.disable()) == [1, 3]


def test_shared_master_id_tells_motors_apart_by_the_reply_id_field(channel, clock):
    with SimMitBus("virtual", channel, MODEL, IDS, clock=clock, master_id=0x00) as sim, \
            MitBus({i: MODEL for i in IDS}, channel=channel, master_id=0x00, timeout=0.5) as bus:
        sim.motors[2].shaft = 0.7
        replies = bus.disable()
        assert sorted(replies) == list(IDS)
        assert [replies[i].p for i in IDS] == pytest.approx([0.0, 0.7, 0.0], abs=1e-3)
    with pytest.raises(CanError, match="same reply id"):
        MitBus({1: MODEL, 17: MODEL}, channel=channel, master_id=0)


@pytest.mark.parametrize("interface, channel, needle", [
    ("socketcan", "can9", "check the channel exists"),
    ("no-such-bus", None, "unknown CAN interface"),
    ("gs_usb", None, "install"),
])
def test_open_errors_are_one_line_bus_errors(interface, channel, needle):
    with pytest.raises(BusError) as e:
        MitBus({1: MODEL}, interface=interface, channel=channel)
    assert needle in str(e.value) and "\n" not in str(e.value)


def test_scan_lists_the_motors_that_answer_and_leaves_them_torque_off(channel, clock):
    from drivers.can.tools import can_ids, scan

    with SimMitBus("virtual", channel, MODEL, [2, 5], clock=clock) as sim:
        sim.motors[5].enabled = True
        found = scan("virtual", channel, MODEL, "1-6")
        assert [r["id"] for r in found] == [2, 5] and found[0]["reply_id"] == 0x82
        assert not any(m.enabled for m in sim.motors.values())
    assert can_ids("1-3,7") == [1, 2, 3, 7]
    with pytest.raises(BusError, match="CAN ID list"):
        can_ids("0-3")


def test_marionette_scan_with_a_can_interface_lists_the_motors_as_json(channel, clock, capsys):
    import json

    from marionette.cli import main

    with SimMitBus("virtual", channel, MODEL, [3], clock=clock):
        rc = main(["scan", "--can-interface", "virtual", "--can-channel", channel, "--vendor", MODEL, "--ids", "1-4",
                   "--json"])
    out = capsys.readouterr()
    assert rc == 0, out.err
    assert [r["id"] for r in json.loads(out.out)] == [3]


def test_udp_multicast_takes_ipv4_groups_only():
    with pytest.raises(BusError, match="IPv6 multicast does not run on loopback"):
        MitBus({1: MODEL}, interface="udp_multicast", channel="ff15:7079:7468:6f6e:6465:6d6f:6d63:6173")
