"""A tiny skinned character as glTF JSON (buffer inline as a data URI), for tests that break it one field at a time."""
import base64
import json

import numpy as np

from rig import Skeleton
from rig.gltf import write_gltf
from rig.skin import Skin


def tiny_skin() -> Skin:
    """Two triangles on a three-joint chain (humanoid_root -> sacroiliac -> l_hip)."""
    skel = Skeleton(["humanoid_root", "sacroiliac", "l_hip"], [-1, 0, 1], [[0, 1, 0], [0, 1.1, 0], [0.1, 1.0, 0]])
    v = np.array([[0, 0.9, 0], [0.1, 0.9, 0], [0.1, 1.1, 0], [0, 1.1, 0]], float)
    joints = np.array([[0, 1, 0, 0], [1, 2, 0, 0], [2, 0, 0, 0], [0, 0, 0, 0]])
    weights = np.array([[0.5, 0.5, 0, 0], [0.7, 0.3, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]], float)
    return Skin(v, np.array([[0, 1, 2], [0, 2, 3]]), joints, weights, skeleton=skel)


def tiny_gltf(tmp_path) -> dict:
    """The tiny character written by rig.gltf.write_gltf, as its JSON document."""
    write_gltf(tiny_skin(), tmp_path / "tiny.gltf")
    return json.loads((tmp_path / "tiny.gltf").read_text())


def blob(doc: dict) -> bytearray:
    return bytearray(base64.b64decode(doc["buffers"][0]["uri"].split(",", 1)[1]))


def set_blob(doc: dict, data: bytes) -> None:
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(bytes(data)).decode()


def patch(doc: dict, accessor: int, values, dtype) -> None:
    """Overwrite the first values of an accessor's bytes (as ``dtype``) in the inline buffer."""
    a = doc["accessors"][accessor]
    start = doc["bufferViews"][a["bufferView"]].get("byteOffset", 0) + a.get("byteOffset", 0)
    raw = np.asarray(values, dtype).tobytes()
    data = blob(doc)
    data[start:start + len(raw)] = raw
    set_blob(doc, data)


def save(doc: dict, path) -> None:
    path.write_text(json.dumps(doc))
