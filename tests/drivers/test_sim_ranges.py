"""A simulated servo checks every write against what the register accepts, as a real one does: out of range is
answered with the error byte and changes nothing (through the unmodified vendor SDKs over a pty)."""
import dynamixel_sdk as dxl
import pytest

from drivers.models import get_model
from drivers.sim import SimBus

from .conftest import sdk_on_pty

DATA_RANGE = 4     # Dynamixel 2.0 status error "data range error"
AX_RANGE = 0x08    # Dynamixel 1.0 status error bit "range error"


@pytest.fixture(autouse=True)
def patient_sdk(monkeypatch):
    """Headroom for the serving thread on a loaded machine (nothing here expects a timeout)."""
    monkeypatch.setattr(dxl.port_handler, "LATENCY_TIMER", 100)


@pytest.fixture
def xl430(clock):
    bus = SimBus("dynamixel2", "xl430-w250", "1", clock=clock)
    with sdk_on_pty(bus) as (port, ph):
        yield port, ph, bus


def test_a_homing_offset_beyond_the_xl430s_range_is_refused_and_the_servo_goes_on(xl430):
    port, ph, bus = xl430
    assert get_model("xl430-w250").family.value_range("Homing_Offset") == (-1_044_479, 1_044_479)
    for value in (2147483647, 1_044_480, -1_044_480):
        assert ph.write4ByteTxRx(port, 1, 20, value & 0xFFFFFFFF) == (dxl.COMM_SUCCESS, DATA_RANGE)
    assert bus.servo(1).get("Homing_Offset") == 0
    assert ph.write4ByteTxRx(port, 1, 20, 1_044_479) == (dxl.COMM_SUCCESS, 0)
    assert ph.read4ByteTxRx(port, 1, 20) == (1_044_479, dxl.COMM_SUCCESS, 0)
    assert ph.read4ByteTxRx(port, 1, 132)[1:] == (dxl.COMM_SUCCESS, 0)      # still serving, still reading


def test_one_byte_registers_and_partial_writes_are_checked(xl430):
    port, ph, bus = xl430
    assert ph.write1ByteTxRx(port, 1, 64, 2) == (dxl.COMM_SUCCESS, DATA_RANGE)       # Torque_Enable is 0 or 1
    assert ph.write1ByteTxRx(port, 1, 98, 128) == (dxl.COMM_SUCCESS, DATA_RANGE)     # Bus_Watchdog is 0..127
    assert ph.write1ByteTxRx(port, 1, 68, 3) == (dxl.COMM_SUCCESS, DATA_RANGE)       # Status_Return_Level 0..2
    # the top byte of Max_Position_Limit alone: the register would read 0x01000FFF
    assert ph.write1ByteTxRx(port, 1, 51, 1) == (dxl.COMM_SUCCESS, DATA_RANGE)
    assert bus.servo(1).get("Max_Position_Limit") == 4095 and not bus.servo(1).torque


def test_dynamixel1_answers_its_range_bit_and_feetech_keeps_the_value(clock):
    with sdk_on_pty(SimBus("dynamixel1", "ax-12a", "1", clock=clock), 1.0) as (port, ph):
        assert ph.write2ByteTxRx(port, 1, 8, 1024) == (dxl.COMM_SUCCESS, AX_RANGE)    # CCW_Angle_Limit 0..1023
        assert ph.read2ByteTxRx(port, 1, 8) == (1023, dxl.COMM_SUCCESS, 0)
    sts = SimBus("feetech-sts", "sts3215", "1", clock=clock)
    sts.write(bytes.fromhex("ff ff 01 05 03 1f ff ff") + bytes([~(1 + 5 + 3 + 0x1F + 0xFF + 0xFF) & 0xFF]))
    assert sts.servo(1).get("Homing_Offset") == 0      # bits above the sign bit (11): no STS offset, not taken
