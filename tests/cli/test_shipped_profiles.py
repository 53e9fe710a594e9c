"""Every shipped profile loads and runs on its simulated twin: the humanoids walk, the leader arms drive one."""
from pathlib import Path

import pytest

from robot.profile import load_profile

PROFILES = Path(__file__).resolve().parents[2] / "profiles"
ALL = sorted(p.name for p in PROFILES.glob("*.toml"))


@pytest.mark.parametrize("name", ALL)
def test_every_shipped_profile_loads(name):
    p = load_profile(PROFILES / name)
    assert p.actuators and p.kind in ("humanoid", "puppet")


@pytest.mark.parametrize("name", [n for n in ALL if load_profile(PROFILES / n).kind == "humanoid"
                                  and not n.startswith("sim_")])
def test_each_shipped_humanoid_walks_on_its_twin(cli, name):
    r = cli("drive", PROFILES / name, "--walk", "--sim", "--duration", "2.5", "--json")
    assert r.code == 0, r.err
    out = r.json()
    assert out["safe_state_ok"] and out["faults"] == {} and out["tracking_error_rad_p50"] < 0.05


@pytest.mark.parametrize("name", [n for n in ALL if load_profile(PROFILES / n).kind == "puppet"
                                  and not n.startswith("sim_")])
def test_each_shipped_leader_arm_drives_the_humanoid_twin(cli, name):
    r = cli("drive", PROFILES / "sim_humanoid.toml", "--puppet", PROFILES / name, "--sim", "--duration", "0.5",
            "--json")
    assert r.code == 0, r.err
    assert r.json()["safe_state_ok"]
