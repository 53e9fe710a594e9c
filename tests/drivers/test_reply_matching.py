"""A late reply is never taken for the answer to a later request: with the simulator's late-reply fault, reads of
two registers of the same size, interleaved, single and grouped, return each register's own value or a NoReply,
never the other's."""
import pytest

import drivers.sim as sim
from drivers import NoReply, open_bus
from drivers.sim import SimBus


@pytest.mark.parametrize("protocol, model, other", [("dynamixel2", "xl430-w250", "Profile_Velocity"),
                                                    ("feetech-sts", "sts3215", "Goal_Velocity")])
def test_late_replies_never_answer_a_later_read(protocol, model, other):
    expect = {"Present_Position": 2048, other: 77}   # registers of one size: their replies look alike
    url = f"sim://{protocol}?name=late-replies"
    simbus = sim.register(url, SimBus(protocol, model, "1-3", faults="late=0.08,late_s=0.02,seed=3"))
    try:
        with open_bus(url, protocol) as bus:
            simbus.faults.late = 0.0
            bus.sync_write([1, 2, 3], other, [77, 77, 77])
            simbus.faults.late = 0.08
            answers = failures = 0
            for k in range(400):
                reg = ("Present_Position", other)[k % 2]
                try:
                    if k % 4 < 2:
                        values = [bus.read(1 + k % 3, reg)]
                    else:
                        values = bus.sync_read([1, 2, 3], reg).tolist()
                except NoReply as e:
                    failures += 1
                    values = list(e.partial.values())
                assert values == [expect[reg]] * len(values), (k, reg, values)
                answers += len(values)
    finally:
        sim.forget(url)
    assert simbus.stats["late"] > 20 and failures > 0 and answers > 400     # the fault did strike, often
