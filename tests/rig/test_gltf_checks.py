"""A glTF file that is wrong in one field is refused with a one-line RigError naming the accessor, view, buffer or
node, never an IndexError, a KeyError, a RecursionError or a character made of garbage."""
import copy
import json

import numpy as np
import pytest

from rig import RigError
from rig.errors import MAX_DEPTH
from rig.gltf import read_gltf

from tests.rig.gltf_files import blob, patch, save, tiny_gltf, tiny_skin


@pytest.fixture
def doc(tmp_path):
    return tiny_gltf(tmp_path)


def _refused(tmp_path, doc, words):
    path = tmp_path / "bad.gltf"
    save(doc, path)
    with pytest.raises(RigError, match=words) as e:
        read_gltf(path)
    assert str(e.value).startswith(f"{path}: ") and "\n" not in str(e.value)
    return e.value


def test_the_tiny_character_reads_back(tmp_path, doc):
    save(doc, tmp_path / "ok.gltf")
    got, want = read_gltf(tmp_path / "ok.gltf"), tiny_skin()
    assert np.allclose(got.vertices, want.vertices, atol=1e-6) and np.array_equal(got.faces, want.faces)


def _edit(doc, where, value):
    d = copy.deepcopy(doc)
    *keys, last = where
    o = d
    for k in keys:
        o = o[k]
    if value is KeyError:
        del o[last]
    else:
        o[last] = value
    return d


PRIM = ("meshes", 0, "primitives", 0)


@pytest.mark.parametrize("where, value, words", [
    (PRIM + ("attributes", "POSITION"), 9, r"mesh 0 primitive 0 POSITION names accessor 9, but the file has 5"),
    (PRIM + ("attributes", "POSITION"), -1, r"POSITION names accessor -1"),
    (PRIM + ("attributes", "POSITION"), "0", r"POSITION names accessor \"0\""),
    (("accessors", 0, "componentType"), 5125, r"accessor 0 \(mesh 0 primitive 0 POSITION\) componentType must be 5126"),
    (("accessors", 0, "componentType"), 1234, r"componentType must be 5126, got 1234"),
    (("accessors", 1, "type"), "VEC3", r"accessor 1 \(mesh 0 primitive 0 JOINTS_0\) type must be VEC4"),
    (("accessors", 0, "count"), 0, r"accessor 0 .* count must be a whole number >= 1, got 0"),
    (("accessors", 0, "count"), 1e12, r"count must be a whole number >= 1, got 1000000000000.0"),
    (("accessors", 0, "count"), 10 ** 12, r"accessor 0 .* needs \d+ bytes of buffer view 0, which has 48"),
    (("accessors", 2, "count"), 3, r"accessor 2 .* WEIGHTS_0\) count is 3, but it must be 4"),
    (("accessors", 4, "count"), 2, r"accessor 4 \(skin 0 inverseBindMatrices\) count is 2, but it must be 3"),
    (("accessors", 0, "byteOffset"), 4, r"accessor 0 .* needs 52 bytes of buffer view 0, which has 48"),
    (("accessors", 0, "byteOffset"), 2, r"byteOffset 2 is not a multiple of its component size 4"),
    (("accessors", 0, "byteOffset"), -4, r"byteOffset must be a whole number >= 0, got -4"),
    (("accessors", 0, "bufferView"), 7, r"accessor 0 .* bufferView names buffer view 7, but the file has 5"),
    (("accessors", 0, "bufferView"), KeyError, r"accessor 0 .* has no bufferView"),
    (("accessors", 0, "sparse"), {"count": 1}, r"accessor 0 .* is sparse"),
    (("bufferViews", 0, "byteStride"), 3, r"buffer view 0 byteStride must be a whole number 4..252, got 3"),
    (("bufferViews", 0, "byteStride"), 8, r"byteStride 8 must be a multiple of 4 and at least .* size 12"),
    (("bufferViews", 0, "byteStride"), 16, r"accessor 0 .* needs 60 bytes of buffer view 0, which has 48"),
    (("bufferViews", 0, "byteLength"), 4000, r"buffer view 0 \(bytes 0..4000\) reaches past buffer 0 \(360 bytes\)"),
    (("bufferViews", 4, "buffer"), 1, r"buffer view 4 buffer names buffer 1, but the file has 1"),
    (("buffers", 0, "byteLength"), 400, r"buffer 0 holds 360 bytes but its byteLength says 400"),
    (("buffers", 0, "uri"), "gone.bin", r"buffer 0 refers to gone.bin: no such buffer file"),
    (("buffers", 0, "uri"), "https://example.com/a.bin", r"only relative files are read"),
    (("buffers", 0, "uri"), "data:application/octet-stream;base64,@@@@", r"buffer 0 data URI is not valid base64"),
    (("buffers", 0, "uri"), "data:text/plain,hello", r"buffer 0 data URI is not base64"),
    (("buffers", 0, "uri"), KeyError, r"buffer 0 has no uri and the file has no GLB binary chunk"),
    (("nodes", 3, "skin"), 4, r"node 3 skin names skin 4, but the file has 1"),
    (("nodes", 3, "mesh"), -2, r"node 3 mesh names mesh -2"),
    (("skins", 0, "joints"), [0, 1, 9], r"skin 0 joints\[2\] names node 9, but the file has 4"),
    (("skins", 0, "joints"), [0, 1, 1], r"skin 0 lists a joint node twice"),
    (("skins", 0, "joints"), [], r"skin 0 has no joints"),
    (("nodes", 2, "children"), [0], r"node 0 is its own ancestor \(the node hierarchy has a cycle\)"),
    (("nodes", 2, "children"), [2], r"node 2 is a child of node 2 and of node 2"),
    (("nodes", 3, "children"), [1], r"node 1 is a child of node 0 and of node 3"),
    (("nodes", 0, "children"), [7], r"node 0 children\[0\] names node 7, but the file has 4"),
    (("nodes", 1, "translation"), [0, 1], r"node 1 translation must be 3 numbers"),
    (("nodes", 1, "rotation"), [0, 0, 0, 0], r"node 1 rotation \[0.0, 0.0, 0.0, 0.0\] is not a unit quaternion"),
    (("nodes", 1, "scale"), [1, 1e300, 1], r"node 1 scale: 1e\+300 is too large"),
    (("nodes", 0, "matrix"), [1e9] * 16, r"node 1: its transform composed from the root is too large"),
    (("nodes", 0, "scale"), [0, 0, 0], r"skin 0: every posed vertex lands on one point"),
    (("asset", "version"), "1.0", r"asset.version is '1.0'; only glTF 2.0 is read"),
    (("meshes", 0, "primitives"), {}, r"mesh 0 has no primitives array"),
    (PRIM + ("attributes",), {"POSITION": 0}, r"mesh 0 primitive 0 lacks POSITION, JOINTS_0 or WEIGHTS_0"),
])
def test_one_wrong_field_names_its_place(tmp_path, doc, where, value, words):
    _refused(tmp_path, _edit(doc, where, value), words)


@pytest.mark.parametrize("accessor, values, dtype, words", [
    (0, [np.nan], "<f4", r"accessor 0 \(mesh 0 primitive 0 POSITION\): nan is not a finite number"),
    (2, [0.5, np.inf], "<f4", r"accessor 2 \(mesh 0 primitive 0 WEIGHTS_0\): inf is not a finite number"),
    (2, [-0.5], "<f4", r"WEIGHTS_0 has a negative weight -0.5"),
    (4, [np.nan], "<f4", r"accessor 4 \(skin 0 inverseBindMatrices\): nan is not a finite"),
    (3, [0, 1, 4], "<u4", r"mesh 0 primitive 0 indices name vertex 4, but POSITION has 4"),
    (1, [0, 3], "<u2", r"mesh 0 primitive 0 JOINTS_0 names joint 3, but skin 0 has 3"),
])
def test_bad_values_in_the_buffer_name_the_accessor(tmp_path, doc, accessor, values, dtype, words):
    patch(doc, accessor, values, dtype)
    _refused(tmp_path, doc, words)


def test_json_level_problems(tmp_path, doc):
    path = tmp_path / "bad.gltf"
    text = json.dumps(doc).replace('"translation": [0.0, 1.0, 0.0]', '"translation": [0.0, NaN, 0.0]')
    path.write_text(text)
    with pytest.raises(RigError, match="NaN is not a number JSON allows"):
        read_gltf(path)
    path.write_text(json.dumps(doc)[:-40])
    with pytest.raises(RigError, match=r"bad.gltf:1: not valid glTF JSON"):
        read_gltf(path)
    path.write_bytes(json.dumps(doc).replace('"humanoid_root"', '"h\\u00fcfte"').encode().replace(b"\\u00fc", b"\xfc"))
    with pytest.raises(RigError, match=r"bad.gltf:1: not UTF-8 text: byte 0xfc"):
        read_gltf(path)
    path.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(RigError, match="nested too deeply|not a glTF file"):
        read_gltf(path)


def test_a_node_chain_deeper_than_the_bound_is_refused_without_recursion(tmp_path, doc):
    n = len(doc["nodes"])
    doc["nodes"][2]["children"] = [n]
    doc["nodes"] += [{"name": f"n{k}", "children": [n + k + 1]} for k in range(1000)] + [{"name": "last"}]
    _refused(tmp_path, doc, f"nested more than {MAX_DEPTH} levels deep")


def test_an_external_buffer_beside_the_file_and_a_glb_read_the_same(tmp_path, doc):
    (tmp_path / "my buffer.bin").write_bytes(bytes(blob(doc)))
    ext = copy.deepcopy(doc)
    ext["buffers"][0]["uri"] = "my%20buffer.bin"
    save(ext, tmp_path / "ext.gltf")
    save(doc, tmp_path / "inline.gltf")
    assert np.array_equal(read_gltf(tmp_path / "ext.gltf").vertices, read_gltf(tmp_path / "inline.gltf").vertices)


def test_a_truncated_glb_names_the_problem(tmp_path):
    from rig.gltf import write_gltf
    write_gltf(tiny_skin(), tmp_path / "ok.glb")
    data = (tmp_path / "ok.glb").read_bytes()
    for cut, words in ((10, "shorter than its header"), (len(data) - 8, "header says .* bytes but the file has")):
        (tmp_path / "cut.glb").write_bytes(data[:cut])
        with pytest.raises(RigError, match=words):
            read_gltf(tmp_path / "cut.glb")
    broken = bytearray(data)
    broken[21] = ord("#")  # inside the JSON chunk
    (tmp_path / "json.glb").write_bytes(bytes(broken))
    with pytest.raises(RigError, match=r"json.glb: not valid glTF JSON: .* \(JSON chunk line 1, column 2\)") as e:
        read_gltf(tmp_path / "json.glb")
    assert e.value.line is None  # a binary file has no lines to point at
    json_end = 20 + int.from_bytes(data[12:16], "little")  # header (12) + JSON chunk header (8) + JSON
    (tmp_path / "nobin.glb").write_bytes(data[:8] + json_end.to_bytes(4, "little") + data[12:json_end])
    with pytest.raises(RigError, match="buffer 0 has no uri and the file has no GLB binary chunk"):
        read_gltf(tmp_path / "nobin.glb")
