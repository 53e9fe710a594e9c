"""The seed's simple XML skeleton format (seed 7.2, Fig 7.2): the H-Anim joint/segment hierarchy as nested elements.

    <Humanoid name="hanim_loa1" version="1.1">
      <Joint name="HumanoidRoot" center="0 0.824 0.0277" llimit="..." ulimit="...">
        <Segment name="sacrum">
          <Site name="..." translation="x y z"/>      (world position at rest)
        </Segment>
        <Joint name="sacroiliac" center="0 0.9149 0.0016"> ... </Joint>
      </Joint>
    </Humanoid>

Centres are world positions at rest in metres; llimit/ulimit are per-axis rotation limits in radians (x y z).
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .errors import RigError, check_depth
from .skeleton import Site, Skeleton
from .xmlnodes import escape, floats, parse_xml


def read_seed_xml(path: str | os.PathLike) -> Skeleton:
    root = parse_xml(path)
    if root.tag != "Humanoid":
        raise RigError(f"expected <Humanoid> as the top element, found <{root.tag}>", path, root.line)
    names, parents, centers, lo, hi, segs, sites = [], [], [], [], [], [], []
    seen: set[str] = set()
    joints = [c for c in root.children if c.tag == "Joint"]
    others = [c for c in root.children if c.tag != "Joint"]
    if others:
        raise RigError(f"unknown element <{others[0].tag}> in <Humanoid>", path, others[0].line)
    if len(joints) != 1:
        raise RigError(f"<Humanoid> needs exactly one root <Joint>, found {len(joints)}", path, root.line)
    stack = [(joints[0], -1, 1)]  # (element, parent index, depth): parents are read before children
    while stack:
        node, parent, depth = stack.pop()
        if node.tag != "Joint":
            raise RigError(f"unknown element <{node.tag}> (expected Joint)", path, node.line)
        name = node.attrib.get("name")
        if not name:
            raise RigError("<Joint> without a name", path, node.line)
        if name in seen:
            raise RigError(f"joint {name!r} appears twice", path, node.line)
        check_depth(depth, f"joint {name!r}", path, node.line)
        c = floats(node, "center", 3, path)
        if c is None:
            raise RigError(f"joint {name!r} has no center", path, node.line)
        me = len(names)
        seen.add(name)
        names.append(name)
        parents.append(parent)
        centers.append(c)
        lo.append(floats(node, "llimit", 3, path, [-np.pi] * 3))
        hi.append(floats(node, "ulimit", 3, path, [np.pi] * 3))
        segs.append("")
        kids = []
        for ch in node.children:
            if ch.tag == "Segment":
                segs[me] = ch.attrib.get("name", "")
                for s in ch.children:
                    if s.tag != "Site":
                        raise RigError(f"unknown element <{s.tag}> in a Segment (expected Site)", path, s.line)
                    t = floats(s, "translation", 3, path)
                    if t is None or not s.attrib.get("name"):
                        raise RigError("<Site> needs a name and a translation", path, s.line)
                    sites.append((s.attrib["name"], me, t))
            else:
                kids.append((ch, me, depth + 1))
        stack.extend(reversed(kids))
    centers = np.array(centers, float)
    site_objs = [Site(n, j, np.asarray(t, float) - centers[j]) for n, j, t in sites]
    try:
        return Skeleton(names, parents, centers, lo, hi, segs, site_objs, root.attrib.get("name", Path(path).stem))
    except RigError as e:
        raise RigError(e.message, path, root.line) from None


def write_seed_xml(skel: Skeleton, path: str | os.PathLike) -> None:
    out = [f'<?xml version="1.0" encoding="UTF-8"?>\n<Humanoid name="{escape(skel.name)}" version="2.0">']
    site_pos = skel.site_positions()

    def v(a):
        return " ".join(f"{x:.9g}" for x in a)

    for i, depth, entering in skel.walk():
        pad = "  " * (depth + 1)
        if not entering:
            out.append(f"{pad}</Joint>")
            continue
        out.append(f'{pad}<Joint name="{escape(skel.names[i])}" center="{v(skel.centers[i])}" '
                   f'llimit="{v(skel.lower[i])}" ulimit="{v(skel.upper[i])}">')
        mine = [(k, s) for k, s in enumerate(skel.sites) if s.joint == i]
        if skel.segments[i] or mine:
            out.append(f'{pad}  <Segment name="{escape(skel.segments[i])}">')
            for k, s in mine:
                out.append(f'{pad}    <Site name="{escape(s.name)}" translation="{v(site_pos[k])}"/>')
            out.append(f"{pad}  </Segment>")
    out.append("</Humanoid>\n")
    Path(path).write_text("\n".join(out))
