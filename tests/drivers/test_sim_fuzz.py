"""The simulator never dies on a packet: any instruction, any address, any length, any bytes, framed validly, to
every engine; afterwards the servo still answers a ping (at whatever ID the packets left it).

One servo a bus: a factory reset puts a servo at ID 1, and two there would rightly garble each other's answers."""
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drivers.codec import dynamixel1, dynamixel2, feetech
from drivers.sim import SimBus

from .conftest import FakeClock

ENGINES = {"dynamixel2": ("xl430-w250", dynamixel2), "dynamixel1": ("ax-12a", dynamixel1),
           "feetech-sts": ("sts3215", feetech), "feetech-scs": ("scs0009", feetech)}


def params():
    """Raw bytes, or an address (anywhere near the table) followed by data, so writes land on every register."""
    addr = st.integers(0, 160)
    data = st.binary(max_size=12)
    return st.one_of(st.binary(max_size=40),
                     st.tuples(addr, data).map(lambda t: bytes([t[0] & 0xFF, t[0] >> 8]) + t[1]),
                     st.tuples(addr, data).map(lambda t: bytes([t[0] & 0xFF]) + t[1]),
                     st.tuples(addr, st.integers(0, 255)).map(lambda t: bytes([t[0] & 0xFF, t[0] >> 8, t[1], 0])))


def packets(codec):
    ids = st.one_of(st.sampled_from([1, 2, codec.BROADCAST_ID]), st.integers(0, 253))
    inst = st.one_of(st.sampled_from(codec.INSTRUCTIONS), st.integers(0, 255))
    return st.tuples(ids, inst, params(), st.floats(0, 3.0))


@pytest.mark.parametrize("protocol", list(ENGINES))
@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_random_packets_never_kill_the_simulator(protocol, data):
    model, codec = ENGINES[protocol]
    clock = FakeClock()
    bus = SimBus(protocol, model, "1", clock=clock)
    for dev_id, inst, p, dt in data.draw(st.lists(packets(codec), min_size=1, max_size=12)):
        bus.write(codec.encode_instruction(dev_id, inst, p))
        bus.read()
        clock.advance(dt)
        bus.step()
    servo = bus.servos[0]
    bus.read()
    bus.write(codec.ping(servo.id))
    frames = codec.split(bus.read())[0]
    assert frames and codec.decode_status(frames[0]).id == servo.id, "the servo no longer answers a ping"
