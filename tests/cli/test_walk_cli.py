"""`marionette walk` and `marionette motion ...` as a user runs them."""
from pathlib import Path

import numpy as np
import pytest

from rig.bvh import read_bvh

PROFILE = Path(__file__).resolve().parents[2] / "profiles" / "sim_humanoid.toml"
KEYS = {"cadence_spm", "step_length_m", "speed_mps", "t_cycle_s", "t_ds_s", "double_support_fraction",
        "stance_fraction", "max_stance_foot_slip_m", "min_zmp_margin_m"}


def test_walk_json_reproduces_the_worked_example_and_writes_h_anim_bvh(cli, tmp_path):
    out, png = tmp_path / "walk.bvh", tmp_path / "curves.png"
    r = cli("walk", "--cadence", "110", "--height", "1.75", "--duration", "6", "--rate", "50", "--out", out,
            "--plot", png, "--json")
    assert r.code == 0, r.err
    s = r.json()
    assert KEYS <= set(s)
    assert s["step_length_m"] == pytest.approx(0.77, abs=0.005)
    assert s["speed_mps"] == pytest.approx(1.41, abs=0.005)
    assert s["t_cycle_s"] == pytest.approx(1.09, abs=0.005)
    assert s["double_support_fraction"] == pytest.approx(0.23, abs=0.005)
    assert s["stance_fraction"] == pytest.approx(0.615, abs=0.001)
    assert s["max_stance_foot_slip_m"] < 1e-3
    clip = read_bvh(out)
    assert clip.frames == 301 and clip.rate == pytest.approx(50.0)
    for name in ("humanoid_root", "l_hip", "r_knee", "l_talocrural", "skullbase"):
        assert name in clip.skeleton.names
    z = clip.root_position[:, 2]
    assert z[-1] - z[0] > 3.0  # it walked forward, on +Z
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"


def test_walk_by_speed_prints_a_readable_line(cli, tmp_path):
    r = cli("walk", "--speed", "1.2", "--duration", "4", "--out", tmp_path / "w.bvh")
    assert r.code == 0, r.err
    assert "steps/min" in r.out and "m/s" in r.out


def test_robot_walk_stays_balanced_inside_its_limits(cli, tmp_path):
    r = cli("walk", "--profile", PROFILE, "--duration", "4", "--out", tmp_path / "robot.bvh", "--json")
    assert r.code == 0, r.err
    s = r.json()
    assert KEYS <= set(s)
    assert s["min_zmp_margin_m"] > 0
    assert s["worst_limit_margin_rad"] >= 0 and s["peak_velocity_ratio"] <= 1.0
    clip = read_bvh(tmp_path / "robot.bvh")
    assert clip.skeleton.height == pytest.approx(0.5, abs=0.01)


@pytest.mark.parametrize("args, words", [
    (["--speed", "1.2", "--cadence", "100"], "one of --speed"),
    (["--cadence", "190"], "steps/min"),
    (["--cadence", "110", "--t-ds", "0.9"], "double support"),
    (["--duration", "0.5"], "too short"),
    (["--height", "12"], "--height"),
])
def test_bad_walk_requests_fail_with_one_line_and_status_2(cli, tmp_path, args, words):
    argv = ["walk", "--out", tmp_path / "w.bvh"] + (args if "--duration" in args else args + ["--duration", "4"])
    r = cli(*argv)
    assert r.code == 2
    assert words in r.err and len(r.err.strip().splitlines()) == 1
    assert not (tmp_path / "w.bvh").exists()


def test_walk_refuses_a_non_bvh_output(cli, tmp_path):
    r = cli("walk", "--duration", "4", "--out", tmp_path / "w.txt")
    assert r.code == 2 and ".bvh" in r.err


@pytest.mark.parametrize("motion, extra", [("run", ["--duration", "4"]), ("jump", []), ("squat", ["--reps", "1"]),
                                           ("forearm", ["--reps", "1"])])
def test_motions_write_bvh(cli, tmp_path, motion, extra):
    out = tmp_path / f"{motion}.bvh"
    r = cli("motion", motion, "--out", out, "--json", *extra)
    assert r.code == 0, r.err
    s = r.json()
    assert s["motion"] == motion and s["lowest_foot_point_m"] >= -1e-6
    clip = read_bvh(out)
    assert clip.frames == s["frames"]
    if motion == "jump":
        assert s["root_height_max_m"] > s["root_height_min_m"] + 0.3


def test_walk_bvh_round_trips_the_motion(cli, tmp_path):
    out = tmp_path / "w.bvh"
    assert cli("walk", "--cadence", "100", "--duration", "4", "--rate", "30", "--out", out).code == 0
    clip = read_bvh(out)
    from retarget.gait import walk
    ref = walk(height=1.75, cadence=100, duration=4.0, rate=30.0).clip
    order = [clip.skeleton.index(n) for n in ref.skeleton.names]  # BVH lists joints depth-first
    np.testing.assert_allclose(clip.positions()[:, order], ref.positions(), atol=1e-5)


def test_walk_along_waypoints_and_bad_waypoints(cli, tmp_path):
    r = cli("walk", "--speed", "1.2", "--duration", "5", "--waypoints", "0,0 0,2 2,4", "--out", tmp_path / "w.bvh",
            "--json")
    assert r.code == 0, r.err
    assert r.json()["max_stance_foot_slip_m"] < 1e-3
    bad = cli("walk", "--duration", "5", "--waypoints", "0,0 1", "--out", tmp_path / "x.bvh")
    assert bad.code == 2 and "--waypoints" in bad.err
