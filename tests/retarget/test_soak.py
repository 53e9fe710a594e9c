"""A supervised walk under 1 % dropped, 1 % corrupted and 1 % late replies, with a servo unplugged and plugged back
(a power cycle) mid-run: every goal the servos took is inside the limits and within the slew limit on the servos'
own clock, the re-powered servo is re-enabled, and the run ends with the safe state confirmed.

Six simulated seconds here (a lost reply costs the bus up to 0.1 s of real time before the next read of its shape,
so a long run is slow in wall time); benchmarks/faults.py runs the same for ten simulated minutes."""
from pathlib import Path

from retarget.soak import soak
from robot.profile import load_profile

PROFILE = Path(__file__).resolve().parents[2] / "profiles" / "sim_humanoid.toml"


def test_a_walk_under_bus_faults_and_a_power_cycle_breaks_no_limit_at_the_servos():
    s = soak(load_profile(PROFILE), 6.0, unplug=(7, 3.0, 0.5))
    assert s.bus_stats["dropped"] > 50 and s.bus_stats["corrupted"] > 50 and s.bus_stats["late"] > 50
    assert s.outside_limits == 0 and s.over_slew == 0
    counts = s.run.supervisor["counts"]
    assert counts.get("reenable") == 1 and counts.get("stop") is None      # the re-powered servo came back
    assert s.run.supervisor["safe_state_ok"]
    assert s.run.stats.ticks + s.run.stats.overruns >= 600
    moved = max(float(g[:, 1].max() - g[:, 1].min()) for g in s.goals.values())
    assert moved > 0.2                                                     # it really walked
