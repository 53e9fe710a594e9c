import numpy as np

from rig.bvh import read_bvh, write_bvh

from tests.retarget.mocap_clips import walk_clip

PROFILE = "profiles/sim_humanoid.toml"


def test_retarget_writes_the_robot_clip_and_reports_what_it_changed(cli, tmp_path):
    write_bvh(walk_clip("mixamo", frames=60, calibration=True), tmp_path / "mixamo.bvh")
    r = cli("retarget", tmp_path / "mixamo.bvh", "--profile", PROFILE, "--out", tmp_path / "robot.bvh", "--json")
    assert r.code == 0, r.err
    rep = r.json()
    assert rep["names"]["convention"] == "mixamo" and rep["frames_dropped"]["frames"] == [0]
    assert rep["feet"]["l_leg"]["stance_frames"] > 20 and rep["clamps_left"]["fraction_of_frames"] == 0.0
    out = read_bvh(tmp_path / "robot.bvh")
    assert out.frames == 60 and "l_knee" in out.skeleton
    assert np.all(out.positions()[:, out.skeleton.index("skullbase"), 1] > 0.3)  # a 0.5 m robot, standing
    text = cli("retarget", tmp_path / "mixamo.bvh", "--profile", PROFILE, "--out", tmp_path / "robot.bvh").out
    assert "dropped frame 0: calibration pose" in text and "clamped frames" in text


def test_a_user_map_and_a_forced_up_axis(cli, tmp_path):
    clip = walk_clip("makehuman", frames=30)
    write_bvh(clip, tmp_path / "mh.bvh")
    (tmp_path / "map.toml").write_text('"upperleg01.L" = "l_hip"\n"lowerleg01.L" = "l_knee"\nroot = "humanoid_root"\n')
    r = cli("retarget", tmp_path / "mh.bvh", "--profile", PROFILE, "--out", tmp_path / "o.bvh", "--map",
            tmp_path / "map.toml", "--up", "z", "--json")
    assert r.code == 0, r.err
    rep = r.json()
    assert rep["names"]["convention"] == "user" and rep["names"]["mapped"] == 3 and rep["up_axis"] == "z"


def test_bad_options_are_one_line_errors(cli, tmp_path):
    write_bvh(walk_clip("cmu", frames=10), tmp_path / "c.bvh")
    r = cli("retarget", tmp_path / "c.bvh", "--profile", PROFILE, "--out", tmp_path / "o.bvh", "--up", "x")
    assert r.code == 2 and r.err.strip().count("\n") == 0 and "--up must be auto, y or z" in r.err
    r = cli("retarget", tmp_path / "c.bvh", "--profile", PROFILE, "--out", tmp_path / "o.txt")
    assert r.code == 2 and "--out must be a .bvh file" in r.err
