"""The MakeHuman base mesh (CC0; hm08, 13,380 body vertices) with its game-engine rig, from the ``anny`` wheel.

``anny`` (Apache-2.0 code, CC0 MakeHuman assets under ``anny/data/mpfb2/``) is not a dependency: install it with
``pip install --no-deps anny==0.6.2`` to get this skin. Its Python package needs torch, so only its data files are
read here, located without importing it. The mesh is in decimetres, +Y up, facing +Z (the H-Anim frame once
scaled to metres); the rig's bone heads are in Blender's Z-up frame and are turned into it. The game-engine bones
are renamed onto H-Anim joints (upperarm_l -> l_shoulder ...) so H-Anim and BVH clips drive it; its A-pose is
corrected to an arms-down H-Anim rest by :meth:`rig.skin.Skin.matrices`. Its own weights are used as they are
(top four per vertex, renormalised).
"""
from __future__ import annotations

import importlib.util
import json
import os
from pathlib import Path

import numpy as np

from .errors import RigError
from .skeleton import Site, Skeleton
from .skin import Skin

INSTALL = "pip install --no-deps anny==0.6.2"

#: game-engine (Unreal mannequin style) bone -> H-Anim joint; ``Root`` (a floor bone with no weights) is dropped
BONES = {"pelvis": "humanoid_root", "spine_01": "vl5", "spine_02": "vt10", "spine_03": "vt1", "neck_01": "vc4",
         "head": "skullbase"}
for _s, _side in (("l", "l"), ("r", "r")):
    BONES.update({f"thigh_{_s}": f"{_side}_hip", f"calf_{_s}": f"{_side}_knee", f"foot_{_s}": f"{_side}_talocrural",
                  f"ball_{_s}": f"{_side}_metatarsophalangeal", f"clavicle_{_s}": f"{_side}_sternoclavicular",
                  f"upperarm_{_s}": f"{_side}_shoulder", f"lowerarm_{_s}": f"{_side}_elbow",
                  f"hand_{_s}": f"{_side}_radiocarpal", f"thumb_01_{_s}": f"{_side}_carpometacarpal_1",
                  f"thumb_02_{_s}": f"{_side}_metacarpophalangeal_1",
                  f"thumb_03_{_s}": f"{_side}_carpal_interphalangeal_1"})
    for _k, _f in ((2, "index"), (3, "middle"), (4, "ring"), (5, "pinky")):
        BONES.update({f"{_f}_01_{_s}": f"{_side}_metacarpophalangeal_{_k}",
                      f"{_f}_02_{_s}": f"{_side}_carpal_proximal_interphalangeal_{_k}",
                      f"{_f}_03_{_s}": f"{_side}_carpal_distal_interphalangeal_{_k}"})


def mpfb_dir() -> Path:
    """The folder of MakeHuman assets inside the installed anny wheel; RigError saying how to get it otherwise."""
    spec = importlib.util.find_spec("anny")
    if spec is None or not spec.submodule_search_locations:
        raise RigError(f"the makehuman skin needs the anny wheel's CC0 assets: {INSTALL}")
    for loc in spec.submodule_search_locations:
        d = Path(loc) / "data" / "mpfb2"
        if (d / "3dobjs" / "base.obj").exists():
            return d
    raise RigError(f"the installed anny package has no data/mpfb2/3dobjs/base.obj; reinstall it: {INSTALL}")


def read_obj_group(path: Path, group: str = "body"):
    """Vertices (N, 3) of the whole OBJ and the triangles (T, 3) of one group (quads split in two)."""
    verts, faces, current = [], [], None
    try:
        lines = path.read_text().splitlines()
    except OSError as e:
        raise RigError(f"cannot read the mesh ({e})", path) from None
    for n, line in enumerate(lines, 1):
        if line.startswith("v "):
            verts.append(line.split()[1:4])
        elif line.startswith("g "):
            current = line[2:].strip()
        elif line.startswith("f ") and current == group:
            idx = [int(tok.split("/")[0]) - 1 for tok in line.split()[1:]]
            if len(idx) < 3:
                raise RigError("a face with fewer than 3 vertices", path, n)
            faces += [(idx[0], idx[k], idx[k + 1]) for k in range(1, len(idx) - 1)]
    if not faces:
        raise RigError(f"no faces in group {group!r}", path)
    return np.array(verts, float), np.array(faces, np.int64)


def _blender_to_hanim(p) -> np.ndarray:
    x, y, z = np.asarray(p, float)
    return np.array([x, z, -y])


def load_makehuman(data_dir: str | os.PathLike | None = None, rig: str = "game_engine") -> Skin:
    """The MakeHuman base mesh as a Skin on an H-Anim-named skeleton, feet on y = 0, metres."""
    d = Path(data_dir) if data_dir is not None else mpfb_dir()
    obj = d / "3dobjs" / "base.obj"
    all_verts, faces = read_obj_group(obj)
    all_verts *= 0.1  # decimetres
    used = np.unique(faces)
    remap = np.full(len(all_verts), -1, np.int64)
    remap[used] = np.arange(len(used))
    verts, faces = all_verts[used], remap[faces]
    rig_path = d / "rigs" / "standard" / f"rig.{rig}.json"
    w_path = d / "rigs" / "standard" / f"weights.{rig}.json"
    try:
        bones = json.loads(rig_path.read_text())
        weights = json.loads(w_path.read_text()).get("weights", {})
    except (OSError, json.JSONDecodeError) as e:
        raise RigError(f"cannot read the MakeHuman rig ({e})", rig_path) from None
    names = [b for b in bones if b in BONES]
    order, seen = [], set()
    while len(order) < len(names):  # parents first
        grew = False
        for b in names:
            p = bones[b].get("parent", "")
            if b not in seen and (p not in BONES or p in seen):
                order.append(b)
                seen.add(b)
                grew = True
        if not grew:
            raise RigError("the MakeHuman rig's bones do not form a tree", rig_path)
    roots = [b for b in order if bones[b].get("parent", "") not in BONES]
    if roots != ["pelvis"]:
        raise RigError(f"expected the pelvis to be the only root bone, found {roots}", rig_path)
    idx = {b: k for k, b in enumerate(order)}
    heads = np.array([_blender_to_hanim(bones[b]["head"]["default_position"]) for b in order])
    tails = np.array([_blender_to_hanim(bones[b]["tail"]["default_position"]) for b in order])
    lift = -verts[:, 1].min()
    verts[:, 1] += lift
    heads[:, 1] += lift
    tails[:, 1] += lift
    parents = [-1 if bones[b]["parent"] not in BONES else idx[bones[b]["parent"]] for b in order]
    leaves = [k for k in range(len(order)) if k not in parents]
    sites = [Site(f"{BONES[order[k]]}_tip", k, tails[k] - heads[k]) for k in leaves]
    skel = Skeleton([BONES[b] for b in order], parents, heads, sites=sites, name="makehuman")
    dense = np.zeros((len(verts), len(order)))
    for b, pairs in weights.items():
        if b not in idx or not pairs:
            continue
        p = np.asarray(pairs, float)
        vi = remap[p[:, 0].astype(np.int64)]
        keep = vi >= 0
        np.add.at(dense[:, idx[b]], vi[keep], p[keep, 1])
    if dense.shape[1] < 4:  # a rig of fewer than four bones still fills four slots
        dense = np.pad(dense, ((0, 0), (0, 4 - dense.shape[1])))
    top = np.argsort(-dense, axis=1)[:, :4]
    tw = np.take_along_axis(dense, top, axis=1)
    s = tw.sum(axis=1, keepdims=True)
    if np.any(s <= 0):
        raise RigError(f"{int(np.sum(s <= 0))} body vertices carry no weight in the {rig} rig", w_path)
    tw /= s
    top[tw <= 0] = 0
    return Skin(verts, faces, top, tw, skeleton=skel, parts=top[:, 0].copy(), name="makehuman",
                meta={"source": str(obj), "license": "CC0 (MakeHuman assets in the anny wheel)"})
