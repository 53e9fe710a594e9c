import time

import pytest

from drivers.can import CanError, MotorFault, NoReply
from drivers.can import cia402_od as ob
from drivers.can.cia402 import Cia402Bus
from drivers.can.cia402_states import CONTROLWORD
from drivers.can.sim.cia402_drive import SimCia402Drive

WAIT_S = 10.0    # bound on waiting for something asynchronous (a heartbeat, an emergency); not a timing assertion


def eventually(fn, what):
    deadline = time.monotonic() + WAIT_S
    while time.monotonic() < deadline:
        if fn():
            return
        time.sleep(0.01)
    raise AssertionError(f"never: {what}")


@pytest.fixture
def drive(channel, clock):
    d = SimCia402Drive(3, channel=channel, clock=clock, max_velocity=10_000)
    b = Cia402Bus([3], channel=channel, heartbeat_ms=50)
    b.setup()
    yield d, b
    b.close()
    d.close()


def test_pdo_mapping_and_nmt_operational(drive):
    d, b = drive
    assert d._mapping(ob.RPDO1_MAP) == [(ob.CONTROLWORD, 16), (ob.TARGET_POSITION, 32)]
    assert d._mapping(ob.TPDO1_MAP) == [(ob.STATUSWORD, 16), (ob.POSITION_ACTUAL, 32)]
    assert d.node.nmt.state == "OPERATIONAL"
    eventually(lambda: 3 in b.heard, "a heartbeat from node 3")
    b.check_alive()


def test_state_machine_to_operation_enabled_and_back(drive, clock):
    d, b = drive
    assert b.state(3) == "SWITCH ON DISABLED"
    b._sdo(3, ob.CONTROLWORD, CONTROLWORD["enable operation"])      # not a transition from here: refused
    assert b.state(3) == "SWITCH ON DISABLED"
    b.enable(3)
    assert b.state(3) == "OPERATION ENABLED" and d.mode == ob.MODES["cyclic_synchronous_position"]
    b.disable(3)
    assert b.state(3) == "SWITCH ON DISABLED"


def test_no_motion_before_operation_enabled(drive, clock):
    d, b = drive
    for _ in range(10):
        clock.advance(0.01)
        got = b.cycle({3: 5000})
    assert got[3][1] == 0 and d.position == 0
    b.enable(3, "profile_position")
    assert d.position == 0                       # enabling takes the present position as its target


def test_cyclic_synchronous_position_follows_each_sync(drive, clock):
    d, b = drive
    b.enable(3)
    for k in range(1, 21):
        clock.advance(0.01)
        got = b.cycle({3: 20 * k})                # 2000 counts/s, inside the drive's 10000
    clock.advance(0.01)
    got = b.cycle({3: 400})
    assert got[3][1] == 400


def test_profile_position_travels_at_the_profile_velocity(drive, clock):
    d, b = drive
    b.enable(3, "profile_position")
    b.move(3, 3000, velocity=2000)
    clock.advance(0.5)
    assert b.position(3) == 1000
    clock.advance(5.0)
    assert b.position(3) == 3000


def test_fault_emergency_names_the_node_and_reset_clears_it(drive, clock):
    d, b = drive
    b.enable(3)
    d.trip(0x2310)
    eventually(lambda: b.emergencies[3], "an emergency from node 3")
    with pytest.raises(MotorFault, match=r"CANopen node 3: emergency 0x2310 \(Current"):
        b.raise_faults()
    with pytest.raises(MotorFault, match="node 3"):
        b.enable(3)
    clock.advance(0.1)
    assert b.cycle({3: 1000})[3][1] == 0         # in FAULT: nothing moves
    b.fault_reset(3)
    assert b.state(3) == "SWITCH ON DISABLED"
    b.raise_faults()
    b.enable(3)
    assert b.state(3) == "OPERATION ENABLED"


def test_a_silent_drive_is_named_by_the_heartbeat_watch(drive):
    d, b = drive
    eventually(lambda: 3 in b.heard, "a heartbeat from node 3")
    d.silence()

    def late():
        try:
            b.check_alive()
        except NoReply as e:
            assert "node 3" in str(e)
            return True
        return False
    eventually(late, "the heartbeat watch noticing node 3")


def test_a_missing_node_is_a_one_line_error(channel):
    b = Cia402Bus([9], channel=channel, sdo_timeout=0.05)
    try:
        with pytest.raises(CanError, match="node 9") as e:
            b.setup()
        assert "\n" not in str(e.value)
    finally:
        b.close()
