import numpy as np

from rig.bvh import read_bvh, write_bvh
from rig.rotation import quat_angle
from tests.retarget.test_keyframes import wavy_clip


def test_keyframes_writes_the_rebuilt_motion_within_the_bound_and_prints_the_keys(cli, tmp_path):
    write_bvh(wavy_clip(), tmp_path / "in.bvh")
    r = cli("keyframes", tmp_path / "in.bvh", tmp_path / "out.bvh", "--max-error", "0.01", "--json")
    assert r.code == 0, r.err
    keys = r.json()
    src, out = read_bvh(tmp_path / "in.bvh"), read_bvh(tmp_path / "out.bvh")
    assert out.frames == src.frames and out.rate == src.rate and keys["keys"] == len(keys["key_frames"])
    # the file keeps nine decimals of a degree, far below the bound
    assert quat_angle(out.rotations, src.rotations).max() <= 0.01 + 1e-7
    assert keys["max_error_rad"] <= 0.01 and keys["keys"] < src.frames / 3
    np.testing.assert_allclose(keys["key_times"], np.array(keys["key_frames"]) / src.rate, atol=1e-6)


def test_keyframes_checks_its_paths_first(cli, tmp_path):
    write_bvh(wavy_clip(10), tmp_path / "in.bvh")
    for args, why in [((tmp_path / "in.bvh", tmp_path / "out.txt"), "must be a .bvh file"),
                      ((tmp_path / "none.bvh", tmp_path / "out.bvh"), "no such file"),
                      ((tmp_path / "in.bvh", tmp_path / "no" / "out.bvh"), "no such directory")]:
        r = cli("keyframes", *args, "--max-error", "0.01")
        assert r.code == 2 and why in r.err and len(r.err.strip().splitlines()) == 1, r.err
    assert not (tmp_path / "out.bvh").exists()
