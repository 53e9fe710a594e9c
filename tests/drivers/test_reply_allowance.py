"""With wire timing on and no fault every ping is answered, at any baud the servos run at: the reply allowance
counts the request's own wire time and the servo's return delay. "Two servos may share ID" is said only where two
do (the simulator's duplicate-ID fault)."""
import pytest

from drivers import NoReply, open_bus
import drivers.sim as sim
from drivers.sim import SimBus


@pytest.fixture
def timed(request):
    made = []

    def make(protocol, model, baud):
        url = f"sim://{protocol}?name={request.node.name}-{baud}"
        made.append(url)
        simbus = sim.register(url, SimBus(protocol, model, "1-3", baud=baud, wire_timing=True))
        return simbus, open_bus(url, protocol, baud)
    yield make
    for url in made:
        sim.forget(url)


@pytest.mark.parametrize("protocol, model, baud", [("dynamixel2", "xl430-w250", 9600),
                                                   ("dynamixel2", "xl430-w250", 1_000_000),
                                                   ("feetech-sts", "sts3215", 38400)])
def test_every_ping_and_read_is_answered_with_wire_timing(timed, protocol, model, baud):
    simbus, bus = timed(protocol, model, baud)
    with bus:
        assert [bus.ping(1 + k % 3) for k in range(24)] == [simbus.model.model_number] * 24
        assert bus.sync_read([1, 2, 3], "Present_Position").tolist() == [2048] * 3
        assert bus.read(2, "Present_Position") == 2048


@pytest.mark.parametrize("baud", [9600, 1_000_000])
def test_only_a_real_collision_says_two_servos_may_share_an_id(timed, baud):
    simbus, bus = timed("dynamixel2", "xl430-w250", baud)
    simbus.add_servo(2)
    with bus:
        with pytest.raises(NoReply, match="two servos may share ID 2"):
            bus.ping(2)
        assert bus.ping(1) == bus.ping(3) == 1060
