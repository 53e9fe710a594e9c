"""A bus whose port vanishes mid-run (the simulator behind a pty stopped, an adapter pulled out) fails every call
with a PortError that says so, from every path: read, write, ping, the flush before each packet, group reads and
writes."""
import pytest

from drivers import PortError, open_bus
from drivers.sim import PtyEndpoint, SimBus

CALLS = {
    "read": lambda bus: bus.read(1, "Present_Position"),
    "write": lambda bus: bus.write(1, "Torque_Enable", 0),
    "ping": lambda bus: bus.ping(1),
    "sync_read": lambda bus: bus.sync_read([1, 2], "Present_Position"),
    "sync_read_bytes": lambda bus: bus.sync_read_bytes([1, 2], bus.family.table["Present_Position"].addr, 2),
    "sync_write": lambda bus: bus.sync_write([1, 2], "Goal_Position", [2048, 2048]),
    "torque": lambda bus: bus.torque([1, 2], False),
}


@pytest.mark.parametrize("protocol, model", [("dynamixel2", "xl430-w250"), ("feetech-sts", "sts3215")])
def test_every_call_on_a_vanished_port_is_a_port_error(protocol, model):
    ep = PtyEndpoint(SimBus(protocol, model, "1-2")).start()
    try:
        bus = open_bus(ep.path, protocol, latency_ms=100)
        assert bus.read(1, "Present_Position") == 2048
    finally:
        ep.close()                                   # the simulator goes away under the open bus
    for name, call in CALLS.items():
        with pytest.raises(PortError, match=r"lost /dev/pts/\d+ \(I/O error\): the adapter was unplugged") as e:
            call(bus)
        assert "\n" not in str(e.value), name
    bus.close()                                      # and closing it afterwards is quiet
