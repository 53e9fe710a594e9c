"""Small stand-ins for the profile's bus and actuator tables (the real ones live in the profile loader), and the
drivers tests' fake clock and per-test CAN channel."""
from dataclasses import dataclass, field

from tests.drivers.can.conftest import channel  # noqa: F401  (fixture)
from tests.drivers.conftest import clock  # noqa: F401  (fixture)


@dataclass
class BusSpec:
    name: str
    protocol: str
    options: dict = field(default_factory=dict)


@dataclass
class ActuatorSpec:
    name: str
    id: int
    model: str
    lower: float
    upper: float
    max_velocity: float
    options: dict = field(default_factory=dict)
