"""The shipped CAN profiles: their tables carry what MitGroup needs, and the simulated twin runs."""
import tomllib
from pathlib import Path

import pytest

from rig import humanoid
from robot.mit_group import MitGroup

from .conftest import ActuatorSpec, BusSpec

PROFILES = Path(__file__).resolve().parents[2] / "profiles"
ACTUATOR_KEYS = {"bus", "id", "model", "joint", "axis", "lower", "upper", "max_velocity"}


def specs(path, channel=None):
    raw = tomllib.loads(path.read_text())
    (bname, bus), = raw["buses"].items()
    options = {k: v for k, v in bus.items() if k != "protocol"}
    if channel:
        options["channel"] = channel
    acts = [ActuatorSpec(n, a["id"], a["model"], a["lower"], a["upper"], a["max_velocity"],
                         {k: v for k, v in a.items() if k not in ACTUATOR_KEYS}) for n, a in raw["actuators"].items()]
    return raw, BusSpec(bname, bus["protocol"], options), acts


@pytest.mark.parametrize("name", ["damiao_humanoid12.toml", "sim_damiao_humanoid12.toml"])
def test_profile_tables(name):
    raw, bus, acts = specs(PROFILES / name)
    skel = humanoid(raw["body"]["loa"], raw["body"]["height"])
    assert bus.protocol == "mit-can" and len(acts) == 12
    assert sorted(a.id for a in acts) == list(range(1, 13))
    for a, table in zip(acts, raw["actuators"].values()):
        assert table["joint"] in skel and a.model.startswith("damiao-")
        assert a.options["kp"] > 0 and a.options["kd"] > 0


def test_simulated_twin_checks_enables_and_lets_go(channel):
    _, bus, acts = specs(PROFILES / "sim_damiao_humanoid12.toml", channel)
    assert bus.options["simulate"] is True and bus.options["interface"] == "virtual"
    with MitGroup(bus, acts) as g:
        rows = g.check()
        assert [r["model"] for r in rows][:6] == ["damiao-dm4340", "damiao-dm4340", "damiao-dm8009",
                                                  "damiao-dm8009", "damiao-dm4340", "damiao-dm4310"]
        g.enable()
        sim = g.sim
        assert all(m.enabled for m in sim.motors.values())
    assert not any(m.enabled for m in sim.motors.values())
