from pathlib import Path

import numpy as np
import pytest

from rig import Clip, RigError, humanoid, namemaps
from rig.bvh import format_bvh, parse_bvh, read_bvh, write_bvh
from rig.rotation import quat_from_euler

DATA = Path(__file__).parent / "data"


def _by_name(clip_a, clip_b):
    idx = clip_b.skeleton.indices(clip_a.skeleton.names)
    return clip_a.positions(), clip_b.positions()[:, idx]


def test_clip_bvh_clip_round_trip_reproduces_every_joint(tmp_path):
    s = humanoid(2)
    rng = np.random.default_rng(0)
    clip = Clip(s, quat_from_euler(rng.uniform(-2, 2, (40, len(s), 3)), "XYZ"), rng.normal(size=(40, 3)), 60.0)
    write_bvh(clip, tmp_path / "a.bvh")
    back = read_bvh(tmp_path / "a.bvh")
    assert back.frames == 40 and back.rate == pytest.approx(60.0)
    a, b = _by_name(clip, back)
    assert np.abs(a - b).max() < 1e-6
    # and again through our own writer with the layout it read
    write_bvh(back, tmp_path / "b.bvh")
    again = read_bvh(tmp_path / "b.bvh")
    assert np.abs(again.positions() - back.positions()).max() < 1e-6


def test_cmu_style_file_zyx_with_zero_length_hip_joints(tmp_path):
    clip = read_bvh(DATA / "cmu_style.bvh")
    s = clip.skeleton
    assert clip.frames == 3 and len(s) == 18 and clip.rate == pytest.approx(1 / 0.008333)
    assert np.allclose(s.offsets[s.index("LHipJoint")], 0)
    assert clip.meta["bvh_channels"]["Hips"] == ["Xposition", "Yposition", "Zposition", "Zrotation", "Yrotation",
                                                 "Xrotation"]
    # root position comes straight from the position channels
    assert np.allclose(clip.root_position[:, 0], [9.3, 10.3, 11.3])
    # a hand computation of the left knee at frame 1: Hips -> LHipJoint -> LeftUpLeg -> LeftLeg, ZYX intrinsic
    rows = np.loadtxt(DATA / "cmu_style.bvh", skiprows=sum(1 for _ in open(DATA / "cmu_style.bvh")) - 3)
    r = rows[1]

    def zyx(a):
        z, y, x = np.radians(a)
        rz = np.array([[np.cos(z), -np.sin(z), 0], [np.sin(z), np.cos(z), 0], [0, 0, 1]])
        ry = np.array([[np.cos(y), 0, np.sin(y)], [0, 1, 0], [-np.sin(y), 0, np.cos(y)]])
        rx = np.array([[1, 0, 0], [0, np.cos(x), -np.sin(x)], [0, np.sin(x), np.cos(x)]])
        return rz @ ry @ rx

    hips, lhip, upleg = zyx(r[3:6]), zyx(r[6:9]), zyx(r[9:12])
    knee = r[:3] + hips @ lhip @ np.array([1.36306, -1.79463, 0.83929]) + hips @ lhip @ upleg @ np.array(
        [2.44811, -6.72613, 0])
    assert np.allclose(clip.positions()[1, s.index("LeftLeg")], knee, atol=1e-9)
    write_bvh(clip, tmp_path / "cmu.bvh")
    assert np.abs(read_bvh(tmp_path / "cmu.bvh").positions() - clip.positions()).max() < 1e-6
    assert "Zrotation Yrotation Xrotation" in (tmp_path / "cmu.bvh").read_text()


def test_blender_style_crlf_tabs_z_up_and_six_channel_joints(tmp_path):
    clip = read_bvh(DATA / "blender_style.bvh")
    s = clip.skeleton
    assert s.names == ["pelvis", "thigh.L", "shin.L", "spine"]
    assert clip.offsets is not None  # thigh.L has its own position channels
    p = clip.positions()[1]
    ax, ay, az = np.radians([10.0, -5.0, 30.0])
    rx = np.array([[1, 0, 0], [0, np.cos(ax), -np.sin(ax)], [0, np.sin(ax), np.cos(ax)]])
    ry = np.array([[np.cos(ay), 0, np.sin(ay)], [0, 1, 0], [-np.sin(ay), 0, np.cos(ay)]])
    rz = np.array([[np.cos(az), -np.sin(az), 0], [np.sin(az), np.cos(az), 0], [0, 0, 1]])
    root = np.array([0.5, 0.2, 0.93])
    assert np.allclose(p[0], root)
    assert np.allclose(p[1], root + rx @ ry @ rz @ np.array([0.12, 0.01, -0.06]))  # channels replace the OFFSET
    write_bvh(clip, tmp_path / "b.bvh")
    back = read_bvh(tmp_path / "b.bvh")
    assert np.abs(back.positions() - clip.positions()).max() < 1e-6
    assert back.meta["bvh_channels"]["thigh.L"][:3] == ["Xposition", "Yposition", "Zposition"]


def test_name_maps_recognise_cmu_mixamo_and_hanim_files(tmp_path):
    clip = read_bvh(DATA / "cmu_style.bvh")
    kind, m = namemaps.detect(clip.skeleton.names)
    assert kind == "cmu" and m["LeftUpLeg"] == "l_hip" and m["Hips"] == "humanoid_root" and "LHipJoint" not in m
    mix = ["mixamorig:Hips", "mixamorig:LeftUpLeg", "mixamorig:LeftLeg", "mixamorig:RightHandIndex1"]
    kind, m = namemaps.detect(mix)
    assert kind == "mixamo" and m["mixamorig:LeftLeg"] == "l_knee"
    assert m["mixamorig:RightHandIndex1"] == "r_metacarpophalangeal_2"
    kind, m = namemaps.detect(["HumanoidRoot", "l_ankle", "l_knee"])
    assert kind == "hanim" and m["l_ankle"] == "l_talocrural"
    (tmp_path / "map.toml").write_text('Bip01_Pelvis = "humanoid_root"\nBip01_L_Thigh = "l_hip"\n')
    user = namemaps.load_map(tmp_path / "map.toml")
    assert namemaps.apply(["Bip01_L_Thigh", "other"], user) == {"Bip01_L_Thigh": "l_hip"}
    (tmp_path / "bad.toml").write_text('Bip01_L_Thigh = "l_thigh_bone"\n')
    with pytest.raises(RigError, match="not an H-Anim joint name"):
        namemaps.load_map(tmp_path / "bad.toml")


GOOD = """HIERARCHY
ROOT hips
{
  OFFSET 0 1 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT knee
  {
    OFFSET 0 -0.5 0
    CHANNELS 3 Zrotation Yrotation Xrotation
    End Site
    {
      OFFSET 0 -0.5 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.01
0 1 0 0 0 0 0 0 10
0 1 0 0 0 0 0 0 20
"""


def _bad(tmp_path, text):
    p = tmp_path / "bad.bvh"
    p.write_text(text)
    with pytest.raises(RigError) as e:
        read_bvh(p)
    return e.value


@pytest.mark.parametrize("broken, line, words", [
    (GOOD.replace("0 1 0 0 0 0 0 0 20\n", ""), 19, "motion rows missing"),
    (GOOD.replace("0 1 0 0 0 0 0 0 20", "0 1 0 0 0 0 0 0"), 20, "row is short: 8 values"),
    (GOOD.replace("0 1 0 0 0 0 0 0 20", "0 1 0 0 0 0 0 0 20 5"), 20, "row is long"),
    (GOOD.replace("0 1 0 0 0 0 0 0 20", "0 1 0 0 0 0 zero 0 20"), 20, "not a number"),
    (GOOD.replace("CHANNELS 3 Zrotation", "CHANNELS 4 Zrotation"), 9, "CHANNELS says 4 but lists 3"),
    (GOOD.replace("CHANNELS 3 Zrotation Yrotation Xrotation", "CHANNELS 3 Zrotation Yrotation Wrotation"), 9,
     "unknown channel 'Wrotation'"),
    (GOOD.replace("OFFSET 0 -0.5 0\n    CHANNELS", "OFFSET 0 -0.5 0\n    SCALE 2\n    CHANNELS"), 9,
     "unknown keyword 'SCALE'"),
    (GOOD.replace("Frames: 2", "Frames: two"), 17, "Frames: needs a number"),
    # Python's float() and int() take these; no BVH writer does, and numpy's reader refuses them
    (GOOD.replace("Frames: 2", "Frames: \u0662"), 17, "Frames: needs a number, found '\u0662'"),
    (GOOD.replace("CHANNELS 3 Zrotation", "CHANNELS \u0663 Zrotation"), 9, "expected a whole number for the channel"),
    (GOOD.replace("OFFSET 0 1 0", "OFFSET 0 1_0 0"), 4, "expected a number for OFFSET y, found '1_0'"),
    (GOOD.replace("0 1 0 0 0 0 0 0 20", "0 1 0 0 0 0 0 0 2_0"), 20, "not a number: '2_0'"),
    (GOOD.replace("0 1 0 0 0 0 0 0 20", "0 1 0 0 0 0 0 0 \uff12"), 20, "not a number: '\uff12'"),
    (GOOD[:GOOD.index("MOTION")].rsplit("}", 1)[0], None, "no MOTION section|ends inside the hierarchy"),
    ("", 1, "empty file"),
    ("HELLO\n", 1, "expected HIERARCHY"),
    # numbers a motor or a render cannot use, each on the line that holds it
    (GOOD.replace("OFFSET 0 -0.5 0\n    CHANNELS", "OFFSET 0 nan 0\n    CHANNELS"), 8, "OFFSET y: nan is not a finite"),
    (GOOD.replace("OFFSET 0 1 0", "OFFSET -inf 1 0"), 4, "OFFSET x: -inf is not a finite"),
    (GOOD.replace("OFFSET 0 1 0", "OFFSET 0 1e400 0"), 4, "inf is not a finite"),
    (GOOD.replace("OFFSET 0 1 0", "OFFSET 0 1e300 0"), 4, "too large"),
    (GOOD.replace("0 1 0 0 0 0 0 0 20", "0 1 0 0 NaN 0 0 0 20"), 20, "motion value: nan is not a finite"),
    (GOOD.replace("0 1 0 0 0 0 0 0 20", "0 1 0 0 0 0 0 0 Infinity"), 20, "motion value: inf is not a finite"),
    (GOOD.replace("Frame Time: 0.01", "Frame Time: 0"), 18, "Frame Time must be a finite number of seconds"),
    (GOOD.replace("Frame Time: 0.01", "Frame Time: -0.01"), 18, "Frame Time must be"),
    (GOOD.replace("Frame Time: 0.01", "Frame Time: nan"), 18, "Frame Time must be"),
    (GOOD.replace("Frame Time: 0.01", "Frame Time: inf"), 18, "Frame Time must be"),
    (GOOD.replace("Frame Time: 0.01", "Frame Time: 1e-300"), 18, "at least 1e-06"),
    (GOOD.replace("Frames: 2", "Frames: 3"), 20, r"motion rows missing: 'Frames: 3' \(line 17\) but the file has 2"),
    (GOOD.replace("Frames: 2", "Frames: 1"), 20, r"1 motion rows beyond 'Frames: 1' \(line 17\)"),
    (GOOD.replace("CHANNELS 3 Zrotation Yrotation Xrotation", "CHANNELS 7 Zrotation Yrotation Xrotation"), 9,
     "CHANNELS count must be 0..6, got 7"),
    (GOOD.replace("CHANNELS 3 Zrotation", "CHANNELS 3 Zrotation Yrotation Xrotation\n    CHANNELS 3 Zrotation"), 10,
     "a second CHANNELS line"),
    (GOOD.replace("CHANNELS 3 Zrotation Yrotation Xrotation", "CHANNELS 3 Zrotation Zrotation Xrotation"), 9,
     "listed twice"),
])
def test_bad_files_name_the_file_line_and_problem(tmp_path, broken, line, words):
    err = _bad(tmp_path, broken)
    assert err.file.endswith("bad.bvh")
    if line is not None:
        assert err.line == line, str(err)
    import re
    assert re.search(words, str(err)), str(err)
    assert str(err).startswith(err.file)


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(RigError, match="no such file"):
        read_bvh(tmp_path / "nope.bvh")
    with pytest.raises(RigError, match="is a directory"):
        read_bvh(tmp_path)


def test_truncated_motion_never_hangs():
    truncated = GOOD[: GOOD.rindex("20")]  # a download cut off mid-row
    with pytest.raises(RigError, match="short"):
        parse_bvh(truncated, "t.bvh")
    assert parse_bvh(GOOD, "g.bvh").frames == 2
    assert "Frames: 2" in format_bvh(parse_bvh(GOOD, "g.bvh"))


def _chain(depth: int) -> str:
    """A BVH whose joints hang one below the other, ``depth`` joints deep."""
    head = "".join(f"{'ROOT' if i == 0 else 'JOINT'} j{i}\n{{\nOFFSET 0 1 0\nCHANNELS 1 Xrotation\n" for i in range(depth))
    return ("HIERARCHY\n" + head + "End Site\n{\nOFFSET 0 1 0\n}\n" + "}\n" * depth
            + "MOTION\nFrames: 1\nFrame Time: 0.1\n" + " ".join(["5"] * depth) + "\n")


def test_a_deep_hierarchy_reads_and_writes_back_and_a_deeper_one_is_refused():
    from rig.errors import MAX_DEPTH
    clip = parse_bvh(_chain(MAX_DEPTH), "deep.bvh")
    assert len(clip.skeleton) == MAX_DEPTH and clip.skeleton.centers[-1][1] == MAX_DEPTH
    again = parse_bvh(format_bvh(clip), "again.bvh")
    assert np.allclose(again.positions(), clip.positions())
    with pytest.raises(RigError, match=f"joint j{MAX_DEPTH} is nested more than {MAX_DEPTH} levels deep") as e:
        parse_bvh(_chain(1000), "deeper.bvh")
    assert str(e.value).startswith("deeper.bvh:") and e.value.line == 4 * MAX_DEPTH + 2


def test_non_utf8_bytes_are_an_error_naming_the_line_and_a_bom_is_fine(tmp_path):
    p = tmp_path / "latin1.bvh"
    p.write_bytes(GOOD.replace("ROOT hips", "ROOT h\xfcfte").encode("latin-1"))
    with pytest.raises(RigError, match="not UTF-8 text: byte 0xfc at column 7") as e:
        read_bvh(p)
    assert e.value.line == 2 and str(e.value).startswith(str(p))
    p.write_bytes(b"\xef\xbb\xbf" + GOOD.replace("\n", "\r\n").encode())
    assert np.allclose(read_bvh(p).positions(), parse_bvh(GOOD).positions())


def test_a_name_bvh_cannot_hold_is_refused_when_writing():
    s = humanoid(0)
    s.names[0] = "humanoid root"
    with pytest.raises(RigError, match="cannot be written to BVH"):
        format_bvh(Clip.rest(s))


@pytest.mark.parametrize("name, raw, line, words", [
    ("m.toml", b'a = "l_hip"\nb = "l_thigh_bone"\n', 2, "target 'l_thigh_bone' is not an H-Anim joint name"),
    ("m.toml", b'a = "l_hip"\nb = 3\n', 2, "entry 'b' must map to a joint name string"),
    ("m.toml", b'a = "l_hip"\nb = \n', 2, "not valid TOML"),
    ("m.toml", b'a = "l_hip"\nb = "h\xfcfte"\n', 2, "not UTF-8 text: byte 0xfc at column 7"),
    ("m.toml", b"a = " + b"[" * 50_000 + b"]" * 50_000, None, "nested too deeply|not valid TOML"),
    ("m.json", b'{"a": "l_hip",\n "b": NaN}', None, "NaN is not a joint name"),
    ("m.json", b'["l_hip"]', 1, "must be a table of joint names, not a list"),
    ("m.json", b'{"a": "l_hip",\n "b": }', 2, "not valid JSON"),
    ("m.json", b"[" * 100_000 + b"]" * 100_000, None, "nested too deeply"),
])
def test_bad_name_maps_name_the_file_line_and_problem(tmp_path, name, raw, line, words):
    (tmp_path / name).write_bytes(raw)
    with pytest.raises(RigError, match=words) as e:
        namemaps.load_map(tmp_path / name)
    assert e.value.file.endswith(name) and "\n" not in str(e.value)
    if line is not None:
        assert e.value.line == line, str(e.value)
