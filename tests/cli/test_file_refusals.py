"""Body files that are wrong or cannot be drawn: every command says so in one line and exits 2; nothing prints
NaN, nothing writes a blank picture."""
import json

import pytest

HEAD = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n"
LEG = "JOINT k\n{\nOFFSET 0 -1 0\nCHANNELS 3 Zrotation Yrotation Xrotation\nEnd Site\n{\nOFFSET 0 -1 0\n}\n}\n}\n"


def _bvh(tmp_path, rows, body=LEG, name="m.bvh", frame_time="0.1"):
    p = tmp_path / name
    p.write_text(HEAD + body + f"MOTION\nFrames: {len(rows)}\nFrame Time: {frame_time}\n" + "".join(r + "\n" for r in rows))
    return p


def _strict(text):
    def refuse(name):
        raise AssertionError(f"{name} in JSON output")
    return json.loads(text, parse_constant=refuse)


def _one_line_refusal(r, words):
    assert r.code == 2, r.out + r.err
    lines = [l for l in r.err.strip().splitlines() if not l.startswith("note: ")]  # notes say what was adjusted
    assert len(lines) == 1 and words in lines[0], r.err
    assert "NaN" not in r.out and "Infinity" not in r.out


@pytest.mark.parametrize("row, words", [
    ("0 nan 0 0 0 0", "m.bvh:20: motion value: nan is not a finite number"),
    ("0 0 0 inf 0 0", "m.bvh:20: motion value: inf is not a finite number"),
    ("0 0 0 0 -Infinity 0", "m.bvh:20: motion value: -inf is not a finite number"),
    ("0 0 1e999 0 0 0", "m.bvh:20: motion value: inf is not a finite number"),
])
def test_rig_fk_json_refuses_non_finite_files_instead_of_printing_nan(cli, tmp_path, row, words):
    p = _bvh(tmp_path, ["0 0 0 0 0 0", row])
    _one_line_refusal(cli("rig", "fk", p, "--frame", 1, "--json"), words)
    _one_line_refusal(cli("rig", "show", p, "--json"), words)


def test_rig_fk_json_of_the_largest_accepted_values_is_strict_json(cli, tmp_path):
    from rig.errors import MAX_VALUE
    p = _bvh(tmp_path, [f"{MAX_VALUE:g} {-MAX_VALUE:g} {MAX_VALUE:g} {MAX_VALUE:g} 0 {MAX_VALUE:g}"])
    r = cli("rig", "fk", p, "--json")
    assert r.code == 0
    joints = _strict(r.out)["joints"]
    assert joints["r"] == [MAX_VALUE, -MAX_VALUE, MAX_VALUE]


@pytest.mark.parametrize("frame_time, words", [
    ("0", "m.bvh:18: Frame Time must be a finite number of seconds"),
    ("-1", "m.bvh:18: Frame Time must be"),
    ("nan", "m.bvh:18: Frame Time must be"),
])
def test_a_frame_time_a_motor_cannot_follow_is_refused(cli, tmp_path, frame_time, words):
    _one_line_refusal(cli("rig", "fk", _bvh(tmp_path, ["0 0 0 0 0 0"], frame_time=frame_time)), words)


def test_a_non_utf8_file_is_refused_naming_the_line(cli, tmp_path):
    p = tmp_path / "latin.bvh"
    p.write_bytes((HEAD + LEG).replace("ROOT r", "ROOT r\xe9").encode("latin-1") + b"MOTION\nFrames: 0\nFrame Time: 1\n")
    _one_line_refusal(cli("rig", "show", p), "latin.bvh:2: not UTF-8 text: byte 0xe9")


def test_a_thousand_deep_file_is_one_line_not_a_recursion_error(cli_process, tmp_path):
    depth = 1000
    head = "".join(f"{'ROOT' if i == 0 else 'JOINT'} j{i}\n{{\nOFFSET 0 1 0\nCHANNELS 0\n" for i in range(depth))
    p = tmp_path / "deep.bvh"
    p.write_text("HIERARCHY\n" + head + "End Site\n{\nOFFSET 0 1 0\n}\n" + "}\n" * depth
                 + "MOTION\nFrames: 1\nFrame Time: 0.1\n\n")
    r = cli_process("rig", "show", p)
    assert r.code == 2 and "Traceback" not in r.err and r.err.count("\n") == 1
    assert "is nested more than 512 levels deep" in r.err


@pytest.mark.parametrize("rows, body, words", [
    ([], "End Site\n{\nOFFSET 0 1 0\n}\n}\n", "m.bvh: the clip has no frames; nothing to draw"),
    (["0 0 0"], "End Site\n{\nOFFSET 0 0 0\n}\n}\n", "m.bvh: every joint and site of the body is at one point"),
    (["0 0 0 0 0 0", "1e9 0 1e9 0 0 0"], LEG, "m.bvh: the body reaches 1e+09 m from the origin at frame 1"),
])
def test_render_refuses_a_clip_it_cannot_draw(cli, tmp_path, rows, body, words):
    out = tmp_path / "x.png"
    r = cli("render", _bvh(tmp_path, rows, body), "--out", out)
    _one_line_refusal(r, words)
    assert not out.exists()


@pytest.mark.parametrize("height, words", [
    ("1.7", "has no height to scale"),
    ("inf", "'--height': Input should be a finite number"),    # the CLI refuses it before the rig sees it
    ("nan", "'--height': Input should be a finite number"),
])
def test_rig_show_height_of_a_flat_body_or_a_non_finite_height(cli, tmp_path, height, words):
    p = _bvh(tmp_path, ["0 0 0"], "End Site\n{\nOFFSET 1 0 0\n}\n}\n")
    _one_line_refusal(cli("rig", "show", p, "--height", height), words)


def test_render_refuses_a_skin_it_cannot_draw(cli, tmp_path):
    from rig.gltf import write_gltf
    from tests.rig.gltf_files import tiny_skin
    far = tiny_skin()
    far.vertices = far.vertices + 1e8  # a valid file, but the mesh is 100 000 km from its skeleton
    write_gltf(far, tmp_path / "far.glb")
    out = tmp_path / "x.png"
    r = cli("render", _bvh(tmp_path, ["0 0 0 0 0 0"]), "--out", out, "--skin", tmp_path / "far.glb")
    _one_line_refusal(r, f"{tmp_path / 'far.glb'}: skin 'gltf:far.glb' reaches 1e+08 m from the origin; the preview cannot show it past")
    assert not out.exists()
