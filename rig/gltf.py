"""glTF 2.0 skinned characters (.glb / .gltf) in and out: read by our own checked reader (rig.gltf_data), written
through pygltflib.

Reading takes the first node that has both a mesh and a skin: triangle primitives (POSITION, JOINTS_0, WEIGHTS_0,
indices), the skin's joints and inverse bind matrices, and the node hierarchy. The character is placed as the
file poses it (vertex = sum_k w_k global_jk @ inverse_bind_jk @ v, so an armature's scale or Z-up turn is applied),
joint centres are the joints' global positions, and joint names are mapped onto H-Anim (rig.namemaps: Mixamo,
CMU or H-Anim names; a ``prefix:`` is ignored). Weights are used as they are (rows are only renormalised to sum 1).
glTF shares the H-Anim frame: +Y up, +Z forward, metres.

:func:`write_gltf` writes a small binary glTF of a :class:`rig.skin.Skin` (the tests generate their input with it).
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from . import gltf_data as gd
from . import namemaps
from .errors import MAX_VALUE, RigError, check_depth, check_numbers
from .rotation import quat_to_matrix
from .skeleton import Skeleton
from .skin import Skin

_FLOAT, _UBYTE, _USHORT, _UINT = 5126, 5121, 5123, 5125


def _nodes(doc: dict, path: Path) -> tuple[list[dict], np.ndarray, list[np.ndarray]]:
    """The nodes, each node's parent (-1 for roots) and the nodes level by level from the roots (parents first).

    A child named twice, a node that is its own ancestor and a hierarchy deeper than MAX_DEPTH are refused."""
    nodes = gd.items(doc, "nodes", path)
    parent = np.full(len(nodes), -1)
    for i, node in enumerate(nodes):
        kids = node.get("children", [])
        if not isinstance(kids, list):
            raise RigError(f"node {i} children must be an array, got {gd.show(kids)}", path)
        for k in range(len(kids)):
            c = gd.index_of(kids[k], f"node {i} children[{k}]", nodes, "node", path)
            if parent[c] >= 0 or c == i:
                raise RigError(f"node {c} is a child of node {parent[c] if c != i else i} and of node {i}; "
                               "glTF nodes form trees", path)
            parent[c] = i
    levels, frontier, seen = [], np.flatnonzero(parent < 0), 0
    while len(frontier):
        levels.append(frontier)
        seen += len(frontier)
        check_depth(len(levels), f"node {int(frontier[0])}", path)
        frontier = np.flatnonzero(np.isin(parent, frontier))
    if seen < len(nodes):  # every node of a cycle has a parent, so none of them is reached from a root
        reached = np.zeros(len(nodes), bool)
        reached[np.concatenate(levels) if levels else []] = True
        raise RigError(f"node {int(np.flatnonzero(~reached)[0])} is its own ancestor (the node hierarchy has a "
                       "cycle)", path)
    return nodes, parent, levels


def _locals(nodes: list[dict], path: Path) -> np.ndarray:
    """(N, 4, 4) local transforms: a node's matrix (column-major in the file), or its T * R * S."""
    out = np.broadcast_to(np.eye(4), (len(nodes), 4, 4)).copy()
    for i, node in enumerate(nodes):
        what = f"node {i}"
        m = gd.numbers(node, "matrix", 16, what, path)
        if m is not None:
            out[i] = m.reshape(4, 4).T
            continue
        r = gd.numbers(node, "rotation", 4, what, path)
        if r is not None:
            norm = np.linalg.norm(r)
            if not norm > 1e-6:
                raise RigError(f"{what} rotation {r.tolist()} is not a unit quaternion", path)
            x, y, z, w = r / norm
            out[i, :3, :3] = quat_to_matrix(np.array([w, x, y, z]))
        sc = gd.numbers(node, "scale", 3, what, path)
        if sc is not None:
            out[i, :3, :3] = out[i, :3, :3] * sc[None, :]
        t = gd.numbers(node, "translation", 3, what, path)
        if t is not None:
            out[i, :3, 3] = t
    return out


def _globals(doc: dict, path: Path) -> tuple[list[dict], np.ndarray, np.ndarray]:
    """The nodes, the global 4x4 of every node and each node's parent (-1 for roots)."""
    nodes, parent, levels = _nodes(doc, path)
    local = _locals(nodes, path)
    glob = local.copy()
    for level in levels[1:]:  # one batched product per level of the tree
        glob[level] = glob[parent[level]] @ local[level]
    with np.errstate(over="ignore", invalid="ignore"):
        bad = ~(np.isfinite(glob) & (np.abs(glob) <= MAX_VALUE)).all(axis=(1, 2))
    if bad.any():
        raise RigError(f"node {int(np.argmax(bad))}: its transform composed from the root is too large", path)
    return nodes, glob, parent


def read_gltf(path: str | os.PathLike, name_map: dict[str, str] | None = None) -> Skin:
    """A skinned character from a .glb/.gltf file as a :class:`Skin` bound to an H-Anim-named skeleton."""
    path = Path(path)
    doc, blob = gd.load(path)
    data = gd.Data(doc, blob, path)
    nodes, glob, parent = _globals(doc, path)
    meshes, skins = gd.items(doc, "meshes", path), gd.items(doc, "skins", path)
    host = next((i for i, nd in enumerate(nodes) if nd.get("mesh") is not None and nd.get("skin") is not None), None)
    if host is None:
        raise RigError("no skinned mesh in this glTF file (a node with both a mesh and a skin)", path)
    mesh = meshes[gd.reference(nodes[host], "mesh", f"node {host}", meshes, "mesh", path)]
    gskin = skins[gd.reference(nodes[host], "skin", f"node {host}", skins, "skin", path)]
    sname = f"skin {nodes[host]['skin']}"
    jlist = gskin.get("joints")
    if not isinstance(jlist, list) or not jlist:
        raise RigError(f"{sname} has no joints", path)
    joints = [gd.index_of(j, f"{sname} joints[{k}]", nodes, "node", path) for k, j in enumerate(jlist)]
    if len(set(joints)) != len(joints):
        raise RigError(f"{sname} lists a joint node twice", path)
    nj = len(joints)
    verts, faces, jnts, wgts = [], [], [], []
    base = 0
    prims = mesh.get("primitives")
    if not isinstance(prims, list):
        raise RigError(f"mesh {nodes[host]['mesh']} has no primitives array", path)
    for k, prim in enumerate(prims):
        what = f"mesh {nodes[host]['mesh']} primitive {k}"
        prim = gd.obj(prim, what, path)
        if prim.get("mode", 4) != 4:
            continue  # points and lines have no surface to skin
        att = gd.obj(prim.get("attributes"), f"{what} attributes", path)
        if any(att.get(key) is None for key in ("POSITION", "JOINTS_0", "WEIGHTS_0")):
            raise RigError(f"{what} lacks POSITION, JOINTS_0 or WEIGHTS_0", path)
        p = data.accessor(att["POSITION"], f"{what} POSITION", ("VEC3",), (_FLOAT,))
        n = len(p)
        jn = data.accessor(att["JOINTS_0"], f"{what} JOINTS_0", ("VEC4",), (_UBYTE, _USHORT), count=n)
        w = data.accessor(att["WEIGHTS_0"], f"{what} WEIGHTS_0", ("VEC4",), (_FLOAT, _UBYTE, _USHORT), count=n)
        if prim.get("indices") is not None:
            idx = data.accessor(prim["indices"], f"{what} indices", ("SCALAR",), (_UBYTE, _USHORT, _UINT))
            idx = idx.reshape(-1)
            if idx.max() >= n:
                raise RigError(f"{what} indices name vertex {int(idx.max())}, but POSITION has {n}", path)
        else:
            idx = np.arange(n)
        if len(idx) % 3:
            raise RigError(f"{what} has {len(idx)} triangle indices, not a multiple of 3", path)
        if jn.max() >= nj:
            raise RigError(f"{what} JOINTS_0 names joint {int(jn.max())}, but {sname} has {nj}", path)
        if w.min() < 0:
            raise RigError(f"{what} WEIGHTS_0 has a negative weight {float(w.min()):g}", path)
        verts.append(p.astype(float))
        faces.append(idx.reshape(-1, 3) + base)
        jnts.append(jn)
        wgts.append(w.astype(float))
        base += n
    if not verts:
        raise RigError("the skinned mesh has no triangle primitive", path)
    v, f, jn, w = (np.concatenate(x) for x in (verts, faces, jnts, wgts))
    if gskin.get("inverseBindMatrices") is not None:
        ibm = data.accessor(gskin["inverseBindMatrices"], f"{sname} inverseBindMatrices", ("MAT4",), (_FLOAT,),
                            count=nj).reshape(nj, 4, 4).transpose(0, 2, 1)
    else:
        ibm = np.broadcast_to(np.eye(4), (nj, 4, 4))
    # the character as the file poses it
    s = w.sum(axis=1, keepdims=True)
    w = np.divide(w, s, out=np.zeros_like(w), where=s > 0)
    mats = glob[np.asarray(joints)] @ ibm
    v = np.einsum("vk,vkab,vb->va", w, mats[jn][..., :3, :3], v) + np.einsum("vk,vka->va", w, mats[jn][..., :3, 3])
    check_numbers(v, f"{sname}: the posed vertices (joint transforms times inverse bind matrices)", path)
    if not np.ptp(v, axis=0).max() > 0:  # a zero scale or inverse bind matrix: nothing left to draw
        raise RigError(f"{sname}: every posed vertex lands on one point (a zero scale on a joint node, or a zero "
                       "inverse bind matrix?)", path)
    names = [nodes[n].get("name") for n in joints]
    skel, order = _skeleton(names, joints, glob, parent, path, name_map)
    return Skin(v, f, order[jn], w, skeleton=skel, name=f"gltf:{path.name}", meta={"source": str(path)})


def _skeleton(node_names, joints, glob, parent, path, name_map):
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
    raw = [n if isinstance(n, str) and n else f"joint_{k}" for k, n in enumerate(node_names)]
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
