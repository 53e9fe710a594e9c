from pathlib import Path

import numpy as np
import pytest

from rig import Clip, humanoid
from rig.bvh import read_bvh, write_bvh
from rig.rotation import quat_from_euler

DATA = Path(__file__).resolve().parents[1] / "rig" / "data"


def test_rig_show_json_lists_joints_parents_and_centres(cli):
    r = cli("rig", "show", "--json")
    assert r.code == 0
    joints = r.json()["joints"]
    assert len(joints) == 18
    root = joints[0]
    assert root == {"name": "humanoid_root", "parent": None, "center": [0.0, 0.824, 0.0277]}
    byname = {j["name"]: j for j in joints}
    assert byname["l_knee"]["parent"] == "l_hip" and byname["l_knee"]["center"] == [0.104, 0.4867, 0.0308]
    assert len(cli("rig", "show", "--loa", "2", "--json").json()["joints"]) == 71


def test_rig_show_file_and_human_readable_tree(cli):
    r = cli("rig", "show", DATA / "cmu_style.bvh")
    assert r.code == 0 and "LeftUpLeg" in r.out and "joints=18" in r.out
    names = [j["name"] for j in cli("rig", "show", DATA / "cmu_style.bvh", "--json").json()["joints"]]
    assert names[0] == "Hips" and "LHipJoint" in names


def test_rig_convert_between_all_formats(cli, tmp_path):
    assert cli("rig", "convert", DATA / "cmu_style.bvh", tmp_path / "a.x3d").code == 0
    assert cli("rig", "convert", tmp_path / "a.x3d", tmp_path / "a.xml").code == 0
    assert cli("rig", "convert", tmp_path / "a.xml", tmp_path / "a.bvh").code == 0
    a = cli("rig", "show", DATA / "cmu_style.bvh", "--json").json()["joints"]
    b = cli("rig", "show", tmp_path / "a.bvh", "--json").json()["joints"]
    ca, cb = ({j["name"]: j["center"] for j in x} for x in (a, b))
    assert ca.keys() == cb.keys() and all(np.allclose(ca[k], cb[k], atol=1e-9) for k in ca)
    r = cli("rig", "convert", DATA / "cmu_style.bvh", tmp_path / "b.bvh")
    assert r.code == 0 and "3 frames" in r.out
    assert np.abs(read_bvh(tmp_path / "b.bvh").positions() - read_bvh(DATA / "cmu_style.bvh").positions()).max() < 1e-6


def test_rig_fk_prints_world_positions_at_a_frame(cli, tmp_path):
    s = humanoid(1)
    rng = np.random.default_rng(2)
    clip = Clip(s, quat_from_euler(rng.uniform(-1, 1, (10, len(s), 3)), "ZYX"), rng.normal(size=(10, 3)), 30)
    write_bvh(clip, tmp_path / "m.bvh")
    r = cli("rig", "fk", tmp_path / "m.bvh", "--frame", 7, "--json")
    assert r.code == 0
    joints = r.json()["joints"]
    assert set(joints) == set(s.names)
    expect = clip.positions()[7]
    for i, n in enumerate(s.names):
        assert np.allclose(joints[n], expect[i], atol=1e-6)
    assert cli("rig", "fk", tmp_path / "m.bvh", "--frame", -1, "--json").json()["frame"] == 9


@pytest.mark.parametrize("args, words", [
    (["rig", "show", "missing.bvh"], "missing.bvh: no such file"),
    (["rig", "fk", "BAD", "--frame", "99"], "frame 99 is outside the clip"),
    (["rig", "show", "--loa", "7"], "level of articulation 7"),
    (["rig", "convert", "BAD", "out.fbx"], "unknown file type '.fbx'"),
    (["rig", "show", "BADROW"], "bad.bvh:6: motion row is short"),
    (["rig", "show", "--bogus"], "No such option"),
])
def test_errors_are_one_line_with_exit_status_2(cli, tmp_path, args, words):
    good = tmp_path / "good.bvh"
    write_bvh(Clip.rest(humanoid(0), 3), good)
    bad = tmp_path / "bad.bvh"
    text = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\n"
    bad.write_text(text + "MOTION\nFrames: 1\nFrame Time: 0.1\n1 2\n")
    args = [good if a == "BAD" else bad if a == "BADROW" else a for a in args]
    r = cli(*args)
    assert r.code == 2
    lines = r.err.strip().splitlines()
    assert len(lines) == 1 and words.split(":")[-1].strip() in lines[0], r.err
    assert r.out == ""


def test_real_process_exit_status_and_no_traceback(cli_process, tmp_path):
    r = cli_process("rig", "show", tmp_path / "nope.x3d")
    assert r.code == 2 and "Traceback" not in r.err and r.err.count("\n") == 1
    assert "nope.x3d: no such file" in r.err
    ok = cli_process("rig", "show", "--json")
    assert ok.code == 0 and ok.out.startswith('{"joints": [')


def test_a_commands_exit_status_reaches_the_shell():
    import typer

    from marionette.cli import app, main

    @app.command("exit-three", hidden=True)
    def _three():
        raise typer.Exit(3)

    try:
        assert main(["exit-three"]) == 3
    finally:
        app.registered_commands[:] = [c for c in app.registered_commands if c.name != "exit-three"]
