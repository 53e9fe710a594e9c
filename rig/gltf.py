"""glTF 2.0 skinned characters (.glb / .gltf) in and out, through pygltflib.

Reading takes the first node that has both a mesh and a skin: triangle primitives (POSITION, JOINTS_0, WEIGHTS_0,
indices), the skin's joints and inverse bind matrices, and the node hierarchy. The character is placed as the
file poses it (vertex = sum_k w_k global_jk @ inverse_bind_jk @ v, so an armature's scale or Z-up turn is applied),
joint centres are the joints' global positions, and joint names are mapped onto H-Anim (rig.namemaps: Mixamo,
CMU or H-Anim names; a ``prefix:`` is ignored). Weights are used as they are (rows are only renormalised to sum 1).
glTF shares the H-Anim frame: +Y up, +Z forward, metres.

:func:`write_gltf` writes a small binary glTF of a :class:`rig.skin.Skin` (the tests generate their input with it).
"""
from __future__ import annotations

import base64
import os
import warnings
from pathlib import Path

import numpy as np

from . import namemaps
from .errors import RigError
from .rotation import quat_to_matrix
from .skeleton import Skeleton
from .skin import Skin

_DTYPE = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
_NORM = {5121: 255.0, 5123: 65535.0, 5120: 127.0, 5122: 32767.0}


def _load(path: Path):
    import pygltflib
    if not path.exists():
        raise RigError("no such glTF file", path)
    try:
        with warnings.catch_warnings():  # pygltflib warns before failing on a bad header; the error says it
            warnings.simplefilter("ignore")
            g = pygltflib.GLTF2().load(str(path))
    except Exception as e:  # pygltflib raises whatever its JSON/struct parsing raises
        raise RigError(f"not a readable glTF 2.0 file ({type(e).__name__}: {e})", path) from None
    if g is None:
        raise RigError("not a readable glTF 2.0 file", path)
    return g


def _buffer_bytes(g, path: Path, i: int) -> bytes:
    buf = g.buffers[i]
    if buf.uri is None:
        blob = g.binary_blob()
        if blob is None:
            raise RigError(f"buffer {i} has no data", path)
        return blob
    if buf.uri.startswith("data:"):
        return base64.b64decode(buf.uri.split(",", 1)[1])
    f = path.parent / buf.uri
    if not f.exists():
        raise RigError(f"buffer {i} refers to missing file {buf.uri}", path)
    return f.read_bytes()


def _accessor(g, path: Path, index: int, cache: dict) -> np.ndarray:
    """An accessor as a float or int array shaped (count, width); normalised integers become floats."""
    if index >= len(g.accessors):
        raise RigError(f"accessor {index} does not exist", path)
    a = g.accessors[index]
    if getattr(a, "sparse", None) is not None:
        raise RigError(f"accessor {index} is sparse; re-export without sparse accessors", path)
    if a.bufferView is None:
        return np.zeros((a.count, _WIDTH[a.type]))
    bv = g.bufferViews[a.bufferView]
    if bv.buffer not in cache:
        cache[bv.buffer] = _buffer_bytes(g, path, bv.buffer)
    data = cache[bv.buffer]
    dt = np.dtype(_DTYPE[a.componentType]).newbyteorder("<")
    width = _WIDTH[a.type]
    start = (bv.byteOffset or 0) + (a.byteOffset or 0)
    stride = bv.byteStride or dt.itemsize * width
    need = start + stride * (a.count - 1) + dt.itemsize * width if a.count else start
    if need > len(data):
        raise RigError(f"accessor {index} reads past the end of its buffer", path)
    raw = np.lib.stride_tricks.as_strided(np.frombuffer(data, np.uint8, offset=start),
                                          shape=(a.count, dt.itemsize * width), strides=(stride, 1))
    out = np.ascontiguousarray(raw).view(dt).reshape(a.count, width)
    if a.normalized and a.componentType in _NORM:
        out = out.astype(float) / _NORM[a.componentType]
    return out


def _local(node) -> np.ndarray:
    if node.matrix is not None and len(node.matrix) == 16:
        return np.asarray(node.matrix, float).reshape(4, 4).T  # column-major in the file
    m = np.eye(4)
    if node.rotation is not None:
        x, y, z, w = node.rotation
        m[:3, :3] = quat_to_matrix(np.array([w, x, y, z]))
    if node.scale is not None:
        m[:3, :3] = m[:3, :3] * np.asarray(node.scale, float)[None, :]
    if node.translation is not None:
        m[:3, 3] = node.translation
    return m


def _globals(g) -> tuple[np.ndarray, np.ndarray]:
    """Global 4x4 of every node and each node's parent (-1 for roots)."""
    n = len(g.nodes)
    parent = np.full(n, -1)
    for i, node in enumerate(g.nodes):
        for c in node.children or []:
            parent[c] = i
    glob = np.zeros((n, 4, 4))
    done = np.zeros(n, bool)

    def visit(i):
        if done[i]:
            return glob[i]
        glob[i] = _local(g.nodes[i]) if parent[i] < 0 else visit(parent[i]) @ _local(g.nodes[i])
        done[i] = True
        return glob[i]

    for i in range(n):
        visit(i)
    return glob, parent


def read_gltf(path: str | os.PathLike, name_map: dict[str, str] | None = None) -> Skin:
    """A skinned character from a .glb/.gltf file as a :class:`Skin` bound to an H-Anim-named skeleton."""
    path = Path(path)
    g = _load(path)
    host = next((i for i, nd in enumerate(g.nodes) if nd.mesh is not None and nd.skin is not None), None)
    if host is None:
        raise RigError("no skinned mesh in this glTF file (a node with both a mesh and a skin)", path)
    cache: dict = {}
    gskin = g.skins[g.nodes[host].skin]
    if not gskin.joints:
        raise RigError("the glTF skin has no joints", path)
    verts, faces, jnts, wgts = [], [], [], []
    base = 0
    for prim in g.meshes[g.nodes[host].mesh].primitives:
        if prim.mode not in (None, 4):
            continue
        att = prim.attributes
        if att.POSITION is None or att.JOINTS_0 is None or att.WEIGHTS_0 is None:
            raise RigError("a mesh primitive lacks POSITION, JOINTS_0 or WEIGHTS_0", path)
        p = _accessor(g, path, att.POSITION, cache).astype(float)
        idx = (_accessor(g, path, prim.indices, cache).reshape(-1).astype(np.int64) if prim.indices is not None
               else np.arange(len(p)))
        if len(idx) % 3:
            raise RigError("triangle indices are not a multiple of 3", path)
        verts.append(p)
        faces.append(idx.reshape(-1, 3) + base)
        jnts.append(_accessor(g, path, att.JOINTS_0, cache).astype(np.int64))
        wgts.append(_accessor(g, path, att.WEIGHTS_0, cache).astype(float))
        base += len(p)
    if not verts:
        raise RigError("the skinned mesh has no triangle primitive", path)
    v, f, jn, w = (np.concatenate(x) for x in (verts, faces, jnts, wgts))
    nj = len(gskin.joints)
    if jn.max(initial=0) >= nj:
        raise RigError(f"JOINTS_0 names joint {int(jn.max())} but the skin has {nj}", path)
    glob, parent = _globals(g)
    if gskin.inverseBindMatrices is not None:
        ibm = _accessor(g, path, gskin.inverseBindMatrices, cache).astype(float).reshape(nj, 4, 4).transpose(0, 2, 1)
    else:
        ibm = np.broadcast_to(np.eye(4), (nj, 4, 4))
    # the character as the file poses it
    s = w.sum(axis=1, keepdims=True)
    w = np.divide(w, s, out=np.zeros_like(w), where=s > 0)
    mats = glob[np.asarray(gskin.joints)] @ ibm
    v = np.einsum("vk,vkab,vb->va", w, mats[jn][..., :3, :3], v) + np.einsum("vk,vka->va", w, mats[jn][..., :3, 3])
    skel, order = _skeleton(g, gskin.joints, glob, parent, path, name_map)
    return Skin(v, f, order[jn], w, skeleton=skel, name=f"gltf:{path.name}", meta={"source": str(path)})


def _skeleton(g, joints, glob, parent, path, name_map):
    """An H-Anim-named skeleton of the skin's joints, parents first; and for each glTF joint slot its index."""
    joints = list(joints)
    jset = {n: k for k, n in enumerate(joints)}
    jparent = []
    for n in joints:  # nearest ancestor that is a joint of this skin
        p = parent[n]
        while p >= 0 and p not in jset:
            p = parent[p]
        jparent.append(jset.get(p, -1))
    roots = [k for k, p in enumerate(jparent) if p < 0]
    raw = [g.nodes[n].name or f"joint_{k}" for k, n in enumerate(joints)]
    mapping = dict(name_map) if name_map else namemaps.detect(raw)[1]
    names = [mapping.get(n, n) for n in raw]
    if len(set(names)) != len(names):
        names = raw
    centers = glob[joints][:, :3, 3]
    extra = []
    if len(roots) > 1:  # several top joints: hang them from a root at their mean position
        extra = ["skin_root"]
    if len(roots) == 1 and roots[0] == 0 and all(p < k for k, p in enumerate(jparent)):
        order = list(range(len(joints)))  # already parents-first: keep the file's order
    else:
        order, frontier = [], roots
        while frontier:
            order += frontier
            frontier = [k for r in frontier for k, p in enumerate(jparent) if p == r]
    pos = np.empty(len(joints), np.int64)
    pos[order] = np.arange(len(order)) + len(extra)
    all_names = extra + [names[k] for k in order]
    par = ([-1] if extra else []) + [int(pos[jparent[k]]) if jparent[k] >= 0 else (0 if extra else -1)
                                     for k in order]
    cen = ([centers[roots].mean(axis=0)] if extra else []) + [centers[k] for k in order]
    try:
        skel = Skeleton(all_names, par, np.array(cen), name=Path(path).stem)
    except RigError as e:
        raise RigError(f"skin joints do not form one tree: {e}", path) from None
    return skel, pos


def write_gltf(skin: Skin, path: str | os.PathLike, names: list[str] | None = None, armature=None) -> None:
    """Write ``skin`` (bound to a skeleton) as a binary glTF (or .gltf with the buffer inline): joints as nodes at
    their rest offsets, inverse bind matrices, JOINTS_0/WEIGHTS_0. ``names`` overrides the joint names written
    (e.g. Mixamo names). ``armature`` (4, 4) hangs the skeleton and mesh under a node with that transform, the
    way exporters write a Z-up or centimetre rig (mesh and joints are stored in its frame; the world is the same)."""
    import pygltflib as G
    skel = skin.skeleton
    if skel is None:
        raise RigError("only a skin bound to a skeleton can be written as glTF")
    names = list(skel.names) if names is None else list(names)
    nj = len(skel)
    a = np.eye(4) if armature is None else np.asarray(armature, float).reshape(4, 4)
    ai = np.linalg.inv(a)
    verts = skin.vertices @ ai[:3, :3].T + ai[:3, 3]                  # the mesh in the armature's frame
    bind_world = np.linalg.inv(skin.inverse_bind)                     # joint globals at rest ...
    joint_global = bind_world.copy()
    joint_global[:, :3, :3] = joint_global[:, :3, :3] @ a[:3, :3]    # ... as the armature's nodes leave them
    ibm = np.linalg.inv(joint_global) @ a                             # mesh (armature frame) -> joint
    arrays = [verts.astype("<f4"), skin.joints.astype("<u2"), skin.weights.astype("<f4"),
              skin.faces.reshape(-1).astype("<u4"), ibm.transpose(0, 2, 1).astype("<f4")]  # column-major
    blob, views, accessors = b"", [], []
    specs = [(G.FLOAT, "VEC3", G.ARRAY_BUFFER), (G.UNSIGNED_SHORT, "VEC4", G.ARRAY_BUFFER),
             (G.FLOAT, "VEC4", G.ARRAY_BUFFER), (G.UNSIGNED_INT, "SCALAR", G.ELEMENT_ARRAY_BUFFER),
             (G.FLOAT, "MAT4", None)]
    for arr, (ctype, kind, target) in zip(arrays, specs):
        data = np.ascontiguousarray(arr).tobytes()
        views.append(G.BufferView(buffer=0, byteOffset=len(blob), byteLength=len(data), target=target))
        count = len(arr) if kind != "SCALAR" else arr.size
        acc = G.Accessor(bufferView=len(views) - 1, componentType=ctype, count=int(count), type=kind)
        if kind == "VEC3":
            acc.min, acc.max = arr.min(axis=0).tolist(), arr.max(axis=0).tolist()
        accessors.append(acc)
        blob += data + b"\0" * (-len(data) % 4)
    off = skel.offsets @ ai[:3, :3].T                                  # offsets in the armature's frame
    off[0] = ai[:3, :3] @ skel.centers[0] + ai[:3, 3]
    nodes = [G.Node(name=names[j], translation=off[j].tolist(),
                    children=[int(c) for c in np.flatnonzero(skel.parents == j)]) for j in range(nj)]
    nodes.append(G.Node(name="body", mesh=0, skin=0))
    top = [0, nj]
    if armature is not None:
        nodes.append(G.Node(name="Armature", matrix=a.T.reshape(-1).tolist(), children=[0, nj]))
        top = [nj + 1]
    prim = G.Primitive(attributes=G.Attributes(POSITION=0, JOINTS_0=1, WEIGHTS_0=2), indices=3, mode=4)
    gl = G.GLTF2(asset=G.Asset(version="2.0", generator="marionette"), scene=0,
                 scenes=[G.Scene(nodes=top)], nodes=nodes, meshes=[G.Mesh(primitives=[prim])],
                 skins=[G.Skin(joints=list(range(nj)), inverseBindMatrices=4, skeleton=0)],
                 accessors=accessors, bufferViews=views, buffers=[G.Buffer(byteLength=len(blob))])
    gl.set_binary_blob(blob)
    if Path(path).suffix.lower() == ".gltf":  # one self-contained JSON file: the buffer as a data URI
        gl.convert_buffers(G.BufferFormat.DATAURI)
        gl.save_json(str(path))
    else:
        gl.save_binary(str(path))
