import numpy as np
import pytest

import drivers.sim as sim
from drivers import BusError
from retarget.record import read_recording
from rig.bvh import read_bvh
from robot.profile import load_profile

PUPPET = "profiles/sim_puppet_arm.toml"
URL = "sim://feetech-sts?model=sts3215&ids=1-6"


def test_record_captures_the_puppet_alone_torque_off_and_export_makes_it_bvh(cli, tmp_path):
    sim.forget()
    r = cli("record", PUPPET, "--out", tmp_path / "cap.mcap", "--duration", "0.5", "--rate", "100", "--json")
    assert r.code == 0, r.err
    assert "recorded" in r.err and r.json()["torque"] == "off"
    assert not any(sim.bus_for_url(URL).servo(i).torque for i in range(1, 7))
    rec = read_recording(tmp_path / "cap.mcap")
    names = [a.name for a in load_profile(PUPPET).actuators]
    joints, ticks = rec.joints("puppet"), rec.ticks("puppet", "arm")
    assert rec.complete and joints.names == names and ticks.names == names
    assert len(joints.t) == r.json()["ticks"] and np.all(np.diff(joints.t) > 0)
    assert np.ptp(joints.values, axis=0).max() > 0.05           # the simulated hand moved the arm
    assert rec.topics["/puppet/tf"] == len(joints.t)            # the body, for Foxglove's 3D panel
    sim.forget()

    e = cli("export", tmp_path / "cap.mcap", "--out", tmp_path / "cap.bvh", "--json")
    assert e.code == 0, e.err
    clip = read_bvh(tmp_path / "cap.bvh")
    assert clip.frames == e.json()["frames"] and clip.rate == pytest.approx(100.0)
    elbow = clip.positions()[:, clip.skeleton.index("l_wrist")]
    assert np.ptp(elbow, axis=0).max() > 0.01


@pytest.mark.parametrize("out, why", [("cap.txt", "must be a .mcap file"), ("nowhere/cap.mcap", "no such directory"),
                                      ("dir.mcap", "is a directory")])
def test_a_bad_output_path_stops_record_before_any_bus_is_opened(cli, tmp_path, out, why):
    sim.forget()
    (tmp_path / "dir.mcap").mkdir()
    r = cli("record", PUPPET, "--out", tmp_path / out)
    assert r.code == 2 and why in r.err and len(r.err.strip().splitlines()) == 1
    with pytest.raises(BusError, match="no simulated bus is open"):   # the puppet's bus was never opened
        sim.bus_for_url(URL, create=False)


def test_export_names_what_is_wrong_with_its_files(cli, tmp_path):
    (tmp_path / "x.mcap").write_text("hello")
    for args, why in [(("export", tmp_path / "x.mcap", "--out", tmp_path / "x.txt"), "must be a .bvh file"),
                      (("export", tmp_path / "none.mcap", "--out", tmp_path / "x.bvh"), "no such file"),
                      (("export", tmp_path / "x.mcap", "--out", tmp_path / "x.bvh"), "not an MCAP file")]:
        r = cli(*args)
        assert r.code == 2 and why in r.err and len(r.err.strip().splitlines()) == 1, r.err
    assert not (tmp_path / "x.bvh").exists()
