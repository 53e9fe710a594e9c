"""Fuzzing every body-file reader: random bytes and random damage to valid files (truncation, byte flips, huge
numbers, NaN/inf tokens, deep nesting) may only ever raise rig.RigError, in one line; damage that keeps the meaning
(CRLF, tabs, a BOM) and a write-back must read exactly the same. Examples are few and small so the whole set stays
well inside the suite's time; deadline=None because a CI machine's speed is not the property under test."""
import json
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rig import Clip, RigError, humanoid
from rig.bvh import format_bvh, parse_bvh, read_bvh
from rig.formats import read_clip, read_skeleton, write_clip
from rig.gltf import read_gltf, write_gltf
from rig.namemaps import load_map
from rig.rotation import quat_from_euler
from rig.x3d import read_x3d_with_skin, write_x3d

from tests.rig.gltf_files import tiny_gltf, tiny_skin

DATA = __import__("pathlib").Path(__file__).parent / "data"
FUZZ = settings(max_examples=60, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
BAD_NUMBERS = ["nan", "NaN", "inf", "-inf", "Infinity", "1e309", "-1e400", "1e300", "99999999999999999999999",
               "1e-400", "-0", "0x10", "1_0", "", "1e", "--1", "\u0661"]


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


@pytest.fixture(scope="module")
def valid(scratch):
    """One small valid file of every kind, as bytes (a dict that prints as its keys, so a failing example's report
    shows the drawn bytes, not every seed file)."""
    return _Seeds(_seed_files(scratch))


class _Seeds(dict):
    def __repr__(self):
        return f"<seed files {', '.join(self)}>"


def _seed_files(scratch):
    skel = humanoid(1)
    clip = Clip(skel, quat_from_euler(np.random.default_rng(3).uniform(-1, 1, (3, len(skel), 3)), "ZYX"),
                skel.centers[:1].repeat(3, 0), 30)
    out = {"cmu.bvh": (DATA / "cmu_style.bvh").read_bytes(), "blender.bvh": (DATA / "blender_style.bvh").read_bytes()}
    for ext in ("bvh", "x3d", "xml"):
        write_clip(clip, scratch / f"gen.{ext}")
        out[f"gen.{ext}"] = (scratch / f"gen.{ext}").read_bytes()
    write_x3d(tiny_skin().skeleton, scratch / "skin.x3d", tiny_skin())
    out["skin.x3d"] = (scratch / "skin.x3d").read_bytes()
    out["tiny.gltf"] = json.dumps(tiny_gltf(scratch)).encode()
    write_gltf(tiny_skin(), scratch / "tiny.glb")
    out["tiny.glb"] = (scratch / "tiny.glb").read_bytes()
    out["map.toml"] = b'Bip01_Pelvis = "humanoid_root"\n"Bip01 L Thigh" = "l_hip"\n'
    out["map.json"] = b'{"Bip01_Pelvis": "humanoid_root", "Bip01 L Thigh": "l_hip"}'
    return out


def _read(path):
    """The reader a user would reach for this file, returning something comparable."""
    ext = path.suffix
    if ext == ".bvh":
        return read_bvh(path)
    if ext in (".gltf", ".glb"):
        return read_gltf(path)
    if ext in (".toml", ".json"):
        return load_map(path)
    if "skin" in path.name:
        return read_x3d_with_skin(path)
    return read_skeleton(path)


def _only_rig_error(path, data: bytes):
    """Read ``data`` as ``path``; exactly RigError (one line, naming the file) or a result may come out."""
    path.write_bytes(data)
    try:
        return _read(path)
    except RigError as e:
        assert "\n" not in str(e) and str(e).startswith(str(path)), repr(str(e))
        return None


@st.composite
def damaged(draw, data: bytes) -> bytes:
    """``data`` with one to three random injuries of the kinds a download, an editor or an exporter deals out."""
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["truncate", "flip", "number", "nest", "insert", "delete"]))
        n = len(data)
        at = draw(st.integers(0, max(0, n - 1)))
        if kind == "truncate":
            data = data[:at]
        elif kind == "flip" and n:
            data = data[:at] + bytes([data[at] ^ (1 << draw(st.integers(0, 7)))]) + data[at + 1:]
        elif kind == "number":  # replace one number with a bad or extreme one
            spans = [m.span() for m in re.finditer(rb"-?\d+(\.\d+)?(e-?\d+)?", data)]
            if spans:
                a, b = draw(st.sampled_from(spans))
                data = data[:a] + draw(st.sampled_from(BAD_NUMBERS)).encode() + data[b:]
        elif kind == "nest":  # the opening of a structure, many times over
            unit = draw(st.sampled_from([b"JOINT x {\n", b"<Joint name='x' center='0 0 0'>", b"[", b"{\"a\":",
                                         b"<HAnimJoint name='x'>", b"a = ["]))
            data = data[:at] + unit * draw(st.integers(100, 2000)) + data[at:]
        elif kind == "insert":
            data = data[:at] + draw(st.binary(min_size=1, max_size=8)) + data[at:]
        elif kind == "delete":
            data = data[:at] + data[at + draw(st.integers(1, 16)):]
    return data


KINDS = ["cmu.bvh", "blender.bvh", "gen.bvh", "gen.x3d", "gen.xml", "skin.x3d", "tiny.gltf", "tiny.glb",
         "map.toml", "map.json"]


@pytest.mark.parametrize("kind", KINDS)
@FUZZ
@given(data=st.binary(max_size=600))
def test_random_bytes_only_ever_raise_rig_error(scratch, kind, data):
    _only_rig_error(scratch / f"random.{kind}", data)


@pytest.mark.parametrize("kind", KINDS)
@FUZZ
@given(st.data())
def test_damaged_valid_files_only_ever_raise_rig_error(scratch, valid, kind, data):
    got = _only_rig_error(scratch / f"damaged.{kind}", data.draw(damaged(valid[kind])))
    ext = kind.rsplit(".", 1)[1]
    if got is None or ext not in ("bvh", "x3d", "xml"):
        return
    # what a reader accepts, however odd, its writer writes back (or refuses in one line) and reads the same
    first = read_clip(scratch / f"damaged.{kind}")
    try:
        write_clip(first, scratch / f"rewritten.{ext}")
    except RigError as e:
        assert "\n" not in str(e)
        return
    second = read_clip(scratch / f"rewritten.{ext}")
    _same(first if ext == "bvh" else first.skeleton, second if ext == "bvh" else second.skeleton)


def _json_paths(doc, at=()):
    """Every place in a small JSON document (test data only, so recursion is fine here)."""
    yield at
    items = doc.items() if isinstance(doc, dict) else enumerate(doc) if isinstance(doc, list) else ()
    for k, v in items:
        if not (isinstance(v, str) and v.startswith("data:")):
            yield from _json_paths(v, at + (k,))


JSON_VALUES = st.one_of(st.none(), st.booleans(), st.integers(-2, 6), st.integers(-2 ** 63, 2 ** 64),
                        st.floats(allow_nan=False), st.text(max_size=4), st.lists(st.integers(-1, 5), max_size=5),
                        st.just({}), st.just([]))


@FUZZ
@given(st.data())
def test_gltf_with_any_field_changed_only_ever_raises_rig_error(scratch, valid, data):
    doc = json.loads(valid["tiny.gltf"])
    for _ in range(data.draw(st.integers(1, 3))):
        where = data.draw(st.sampled_from(list(_json_paths(doc))[1:]))
        o = doc
        for k in where[:-1]:
            o = o[k]
        o[where[-1]] = data.draw(JSON_VALUES)
    _only_rig_error(scratch / "field.gltf", json.dumps(doc).encode())


# --- what must read the same ---------------------------------------------------------------------------------
def _same(a, b):
    """Two reads of one file: the same joints, centres, sites, motion (or skin, or name map)."""
    if isinstance(a, dict):
        assert a == b
        return
    if isinstance(a, tuple):  # X3D with skin
        _same(a[0], b[0])
        assert np.allclose(a[1].vertices, b[1].vertices) and np.array_equal(a[1].faces, b[1].faces)
        return
    if hasattr(a, "faces"):  # glTF skin
        assert np.allclose(a.vertices, b.vertices) and np.array_equal(a.joints, b.joints)
        return _same(a.skeleton, b.skeleton)
    if isinstance(a, Clip):
        assert a.frames == b.frames and np.isclose(a.rate, b.rate)
        assert np.allclose(a.positions(), b.positions(), atol=1e-6)
        assert a.meta.get("bvh_channels") == b.meta.get("bvh_channels")
        return _same(a.skeleton, b.skeleton)
    assert a.names == b.names and np.array_equal(a.parents, b.parents)
    assert np.allclose(a.centers, b.centers, atol=1e-9) and [s.name for s in a.sites] == [s.name for s in b.sites]
    assert np.allclose(a.site_positions(), b.site_positions(), atol=1e-9)


@st.composite
def restyled(draw, data: bytes, toml: bool = False) -> bytes:
    """``data`` with line ends, blanks and a BOM changed in ways that do not change what the file says (TOML
    knows no lone CR line end)."""
    if draw(st.booleans()):
        ends = [b"\r\n", b"\n"] if toml else [b"\r\n", b"\r", b"\n"]
        data = data.replace(b"\r\n", b"\n").replace(b"\n", draw(st.sampled_from(ends)))
    if draw(st.booleans()):
        data = data.replace(b"  ", draw(st.sampled_from([b"\t", b" \t ", b"    "])))
    if draw(st.booleans()):
        data = b"\xef\xbb\xbf" + data
    return data


@pytest.mark.parametrize("kind", ["cmu.bvh", "blender.bvh", "gen.bvh", "gen.x3d", "gen.xml", "skin.x3d",
                                  "tiny.gltf", "map.toml", "map.json"])
@settings(FUZZ, max_examples=12)
@given(st.data())
def test_line_ends_blanks_and_a_bom_read_the_same(scratch, valid, kind, data):
    (scratch / f"plain.{kind}").write_bytes(valid[kind])
    (scratch / f"styled.{kind}").write_bytes(data.draw(restyled(valid[kind], kind.endswith(".toml"))))
    _same(_read(scratch / f"plain.{kind}"), _read(scratch / f"styled.{kind}"))


@FUZZ
@given(angles=st.lists(st.floats(-720, 720), min_size=3, max_size=3), root=st.lists(st.floats(-1e6, 1e6), min_size=3,
                                                                                     max_size=3),
       frames=st.integers(0, 3), fps=st.sampled_from([24, 30, 120, 1000]))
def test_a_written_clip_reads_back_and_writes_back_identically(angles, root, frames, fps):
    skel = humanoid(0 if frames % 2 else 1)
    rot = quat_from_euler(np.radians(np.broadcast_to(angles, (frames, len(skel), 3))), "ZYX")
    clip = Clip(skel, rot, np.broadcast_to(root, (frames, 3)), fps)
    text = format_bvh(clip)
    again = parse_bvh(text, "a.bvh")
    order = again.skeleton.indices(skel.names)  # BVH lists joints depth first, the built-in skeleton does not
    assert again.frames == frames and np.allclose(again.positions()[:, order], clip.positions(), atol=1e-3)
    assert format_bvh(parse_bvh(format_bvh(again), "b.bvh")) == format_bvh(again)


@pytest.mark.parametrize("kind", ["cmu.bvh", "blender.bvh", "gen.bvh", "gen.x3d", "gen.xml"])
def test_valid_files_survive_a_round_trip_through_their_own_format(scratch, valid, kind):
    (scratch / f"src.{kind}").write_bytes(valid[kind])
    ext = kind.rsplit(".", 1)[1]
    first = read_clip(scratch / f"src.{kind}")
    write_clip(first, scratch / f"out.{ext}")
    second = read_clip(scratch / f"out.{ext}")
    _same(first if ext == "bvh" else first.skeleton, second if ext == "bvh" else second.skeleton)
