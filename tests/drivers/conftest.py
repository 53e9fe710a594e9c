from contextlib import contextmanager

import pytest


class FakeClock:
    """A clock for the simulated servos that moves only when a test says so."""

    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t

    def advance(self, dt):
        self.t += dt


@pytest.fixture
def clock():
    return FakeClock()


@contextmanager
def sdk_on_pty(bus, version=2.0):
    """(PortHandler, PacketHandler) of the unmodified dynamixel_sdk on a pty serving ``bus``; all closed after."""
    import dynamixel_sdk as dxl

    from drivers.sim import PtyEndpoint
    with PtyEndpoint(bus) as ep:
        port = dxl.PortHandler(ep.path)
        assert port.openPort()
        try:
            yield port, dxl.PacketHandler(version)
        finally:
            port.closePort()
