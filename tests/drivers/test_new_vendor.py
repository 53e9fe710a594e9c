"""A new servo vendor is a row in the protocol table and a folder: the fictional Acme A-series (tests/drivers/
acme_vendor: codec, model table, bus class, simulator engine) scans, reads and moves on its own simulator, through a
sim:// URL and through a pseudo-terminal, with no edit to drivers/."""
import math

import pytest

from drivers import BusError, open_bus
from drivers.models import get_model
from drivers.protocols import protocol
from drivers.sim import PtyEndpoint, SimBus, forget

from . import acme_vendor


def test_the_vendor_is_one_row_in_the_table():
    row = protocol("acme")
    assert row is acme_vendor.PROTOCOL and row.family == "acme" and row.default_model == "acme-a1"
    assert row.homing_sign is None and get_model("ACME_A2").model_number == 0xAC02
    with pytest.raises(BusError, match="unknown protocol 'acme2'; known: .*acme"):
        protocol("acme2")


def test_a_sim_url_of_the_new_protocol_scans():
    url = "sim://acme?model=acme-a1&ids=1-3"
    try:
        with open_bus(url, "acme") as bus:
            assert bus.scan(range(0, 6)) == [{"id": i, "model": "acme-a1", "model_number": 0xAC01} for i in (1, 2, 3)]
            assert bus.sync_read([1, 2, 3], "Present_Position").tolist() == [512] * 3
    finally:
        forget(url)


def test_the_default_model_comes_from_the_row():
    url = "sim://acme?ids=7"
    try:
        with open_bus(url, "acme") as bus:
            assert bus.scan([6, 7]) == [{"id": 7, "model": "acme-a1", "model_number": 0xAC01}]
    finally:
        forget(url)


def test_over_a_pty_two_models_scan_and_a_goal_moves_the_horn(clock):
    sim = SimBus("acme", "acme-a2", [4, 7], clock=clock)
    sim.add_servo(9, "acme-a1")
    with PtyEndpoint(sim) as ep, open_bus(ep.path, "acme") as bus:
        assert [(r["id"], r["model"]) for r in bus.scan(range(1, 11))] == [(4, "acme-a2"), (7, "acme-a2"),
                                                                           (9, "acme-a1")]
        bus.torque([4, 7, 9], True)
        bus.sync_write([4, 7, 9], "Goal_Position", [600, 400, 700])
        # a sync write has no reply: reading back (the pty serves packets in order) says the servos have it
        assert bus.sync_read([4, 7, 9], "Goal_Position").tolist() == [600, 400, 700]
        clock.advance(2.0)   # servo time on the fake clock
        sim.step()
        got = bus.sync_read([4, 7, 9], "Present_Position").tolist()
        assert got == [600, 400, 700]
        assert math.isclose(sim.servo(4).angle, 88 * get_model("acme-a2").units["position"])
        with pytest.raises(BusError, match="acme servos have no register 'Homing_Offset'"):
            bus.read(4, "Homing_Offset")
