"""The profile-driven commands on the shipped CAN profiles: the CAN groups come from robot/hardware.py."""
from pathlib import Path

PROFILES = Path(__file__).resolve().parents[2] / "profiles"


def test_puppet_drives_the_simulated_damiao_humanoid(cli):
    r = cli("puppet", "--target", PROFILES / "sim_damiao_humanoid12.toml", "--duration", 0.5, "--json")
    assert r.code == 0, r.err
    out = r.json()
    assert out["robot"] == "sim-damiao-humanoid12" and out["ticks"] > 0
    assert out["safe_state"] == "torque_off" and out["safe_state_ok"] is True


def test_drive_walks_the_damiao_humanoid_on_its_simulated_twin(cli):
    r = cli("drive", PROFILES / "damiao_humanoid12.toml", "--walk", "--sim", "--duration", 2, "--json")
    assert r.code == 0, r.err
    out = r.json()
    assert out["robot"] == "damiao-humanoid12 (simulated twin)" and out["ticks"] > 0
    assert out["faults"] == {} and out["safe_state_ok"] is True and out["unconfirmed"] == []
