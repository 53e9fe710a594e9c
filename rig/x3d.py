"""X3D HAnimHumanoid (ISO/IEC 19774): read and write the skeleton, and the skin with its weights when present.

Read: the first ``HAnimHumanoid``; its skeleton ``HAnimJoint`` tree (name, center, llimit, ulimit), segments and
sites; ``USE`` references are skipped; X3D nodes that are not H-Anim (Transform, Shape ...) inside segments are
ignored. Skin: ``skinCoord`` Coordinate points, the skin's IndexedFaceSet faces (polygons fanned into triangles) and
each joint's ``skinCoordIndex``/``skinCoordWeight``. Write: DEF names ``<humanoid>_<joint>`` as the spec expects.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .errors import RigError, check_depth
from .skeleton import Site, Skeleton
from .skin import Skin
from .xmlnodes import Node, escape, floats, parse_xml


def read_x3d(path: str | os.PathLike) -> Skeleton:
    return read_x3d_with_skin(path)[0]


def read_x3d_with_skin(path: str | os.PathLike) -> tuple[Skeleton, Skin | None]:
    top = parse_xml(path)
    hum = next(top.iter("HAnimHumanoid"), None)
    if hum is None:
        raise RigError("no <HAnimHumanoid> in this X3D file", path, top.line)
    hname = hum.attrib.get("name") or hum.attrib.get("DEF") or Path(path).stem
    roots = [c for c in hum.children if c.tag == "HAnimJoint" and "USE" not in c.attrib
             and c.attrib.get("containerField", "skeleton") == "skeleton"]
    if len(roots) != 1:
        raise RigError(f"<HAnimHumanoid> needs exactly one skeleton root HAnimJoint, found {len(roots)}",
                       path, hum.line)
    names, parents, centers, lo, hi, segs, sites, weights = [], [], [], [], [], [], [], []
    seen: set[str] = set()

    stack = [(roots[0], -1, 1)]  # (joint element, parent index, depth): parents are read before children
    while stack:
        node, parent, depth = stack.pop()
        name = node.attrib.get("name")
        if not name:
            raise RigError("<HAnimJoint> without a name", path, node.line)
        if name in seen:
            raise RigError(f"joint {name!r} appears twice in the skeleton", path, node.line)
        check_depth(depth, f"joint {name!r}", path, node.line)
        me = len(names)
        seen.add(name)
        names.append(name)
        parents.append(parent)
        centers.append(floats(node, "center", 3, path, [0.0, 0.0, 0.0]))
        lo.append(_limit(node, "llimit", -np.pi, path))
        hi.append(_limit(node, "ulimit", np.pi, path))
        segs.append("")
        n_idx = len(floats(node, "skinCoordIndex", None, path, []))
        w = floats(node, "skinCoordWeight", None, path, [])
        if n_idx != len(w):
            raise RigError(f"joint {name!r}: {n_idx} skinCoordIndex values but {len(w)} skinCoordWeight values",
                           path, node.line)
        weights.append((me, node, w))
        kids = []
        for ch in node.children:
            if ch.tag == "HAnimJoint" and "USE" not in ch.attrib:
                kids.append((ch, me, depth + 1))
            elif ch.tag == "HAnimSegment":
                segs[me] = ch.attrib.get("name", "")
                for s in ch.iter("HAnimSite"):
                    sites.append(_site(s, me, path))
            elif ch.tag == "HAnimSite":
                sites.append(_site(ch, me, path))
        stack.extend(reversed(kids))

    c = np.array(centers, float)
    site_objs = [Site(n, j, np.asarray(t, float) - c[j]) for n, j, t in sites]
    try:
        skel = Skeleton(names, parents, c, lo, hi, segs, site_objs, hname)
    except RigError as e:
        raise RigError(e.message, path, hum.line) from None
    return skel, _read_skin(hum, weights, path)


def _limit(node, attr, default, path):
    v = floats(node, attr, None, path, None)
    if v is None or len(v) == 0:
        return [default] * 3
    if len(v) != 3:
        raise RigError(f"<HAnimJoint> {attr} needs 3 numbers (x y z), got {len(v)}", path, node.line)
    return v


def _site(s: Node, joint: int, path):
    name = s.attrib.get("name")
    if not name:
        raise RigError("<HAnimSite> without a name", path, s.line)
    return name, joint, floats(s, "translation", 3, path, [0.0, 0.0, 0.0])


def _read_skin(hum: Node, weights, path) -> Skin | None:
    coord = next((c for c in hum.children if c.tag == "Coordinate" and c.attrib.get("containerField") == "skinCoord"),
                 None)
    if coord is None:
        return None
    pts = floats(coord, "point", None, path, [])
    if len(pts) % 3:
        raise RigError("skinCoord point list is not a multiple of 3 numbers", path, coord.line)
    verts = np.array(pts, float).reshape(-1, 3)
    faces = []
    for shape in (c for c in hum.children if c.attrib.get("containerField") == "skin"):
        for ifs in shape.iter("IndexedFaceSet"):
            poly = []
            for v in _indices(ifs, "coordIndex", path, lowest=-1) + [-1]:
                if v < 0:
                    faces += [(poly[0], poly[k], poly[k + 1]) for k in range(1, len(poly) - 1)]
                    poly = []
                else:
                    poly.append(v)
    influences = [dict() for _ in range(len(verts))]
    for joint, node, w in weights:
        idx = _indices(node, "skinCoordIndex", path)
        if w and min(w) < 0:
            raise RigError(f"joint {node.attrib.get('name')!r}: skinCoordWeight {min(w):g} is negative", path,
                           node.line)
        for i, wt in zip(idx, w):
            if not 0 <= i < len(verts):
                raise RigError(f"skinCoordIndex {i} is outside the {len(verts)} skin points", path, node.line)
            influences[i][joint] = influences[i].get(joint, 0.0) + wt
    faces = np.array(faces, np.int64).reshape(-1, 3)
    if len(faces) and faces.max() >= len(verts):
        raise RigError("the skin's coordIndex refers past the skinCoord points", path, coord.line)
    return Skin.from_influences(verts, faces, influences)


def _indices(node: Node, attr: str, path, lowest: int = 0) -> list[int]:
    """A list of whole-number indices (not below ``lowest``; X3D's coordIndex uses -1 to end a polygon)."""
    vals = floats(node, attr, None, path, [])
    bad = next((v for v in vals if v != int(v) or v < lowest), None)
    if bad is not None:
        raise RigError(f"<{node.tag}> {attr} holds {bad:g}, which is not an index", path, node.line)
    return [int(v) for v in vals]


def write_x3d(skel: Skeleton, path: str | os.PathLike, skin: Skin | None = None) -> None:
    h = escape(skel.name)
    v = lambda a: " ".join(f"{x:.9g}" for x in a)  # noqa: E731
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           '<!DOCTYPE X3D PUBLIC "ISO//Web3D//DTD X3D 4.0//EN" "https://www.web3d.org/specifications/x3d-4.0.dtd">',
           '<X3D profile="Immersive" version="4.0">',
           '  <head><component name="HAnim" level="1"/></head>',
           "  <Scene>",
           f'    <HAnimHumanoid DEF="{h}" name="{h}" version="2.0">']
    per_joint = [([], []) for _ in skel.names]
    if skin is not None:
        for vi in range(len(skin.vertices)):
            for k in range(4):
                if skin.weights[vi, k] > 0:
                    per_joint[skin.joints[vi, k]][0].append(vi)
                    per_joint[skin.joints[vi, k]][1].append(skin.weights[vi, k])
    site_pos = skel.site_positions()

    for i, depth, entering in skel.walk():
        pad = "  " * (depth + 3)
        if not entering:
            out.append(f"{pad}</HAnimJoint>")
            continue
        n = escape(skel.names[i])
        cf = ' containerField="skeleton"' if i == 0 else ""
        attrs = f'DEF="{h}_{n}" name="{n}" center="{v(skel.centers[i])}" llimit="{v(skel.lower[i])}" ' \
                f'ulimit="{v(skel.upper[i])}"'
        if per_joint[i][0]:
            attrs += f' skinCoordIndex="{" ".join(map(str, per_joint[i][0]))}"' \
                     f' skinCoordWeight="{" ".join(f"{w:.6g}" for w in per_joint[i][1])}"'
        out.append(f"{pad}<HAnimJoint{cf} {attrs}>")
        mine = [(k, s) for k, s in enumerate(skel.sites) if s.joint == i]
        if skel.segments[i] or mine:
            seg = escape(skel.segments[i] or f"{skel.names[i]}_segment")
            out.append(f'{pad}  <HAnimSegment DEF="{h}_{seg}" name="{seg}">')
            for k, s in mine:
                out.append(f'{pad}    <HAnimSite DEF="{h}_{escape(s.name)}" name="{escape(s.name)}" '
                           f'translation="{v(site_pos[k])}"/>')
            out.append(f"{pad}  </HAnimSegment>")
    for n in skel.names:
        out.append(f'      <HAnimJoint USE="{h}_{escape(n)}" containerField="joints"/>')
    if skin is not None:
        out.append(f'      <Coordinate DEF="{h}_SkinCoord" containerField="skinCoord" point="{v(skin.vertices.ravel())}"/>')
        idx = " ".join(f"{a} {b} {c} -1" for a, b, c in skin.faces)
        out.append(f'      <Shape containerField="skin"><IndexedFaceSet coordIndex="{idx}">'
                   f'<Coordinate USE="{h}_SkinCoord"/></IndexedFaceSet></Shape>')
    out += ["    </HAnimHumanoid>", "  </Scene>", "</X3D>", ""]
    Path(path).write_text("\n".join(out))
