"""BVH motion files: read and write with our own parser (numpy for the motion block).

Reading keeps the file's joint names, units and channel layout; a clip read from a file writes back with the same
layout. Rotation channels are degrees applied as intrinsic rotations in the listed order (``Zrotation Yrotation
Xrotation`` means R = Rz Ry Rx). Position channels on a joint replace the matching component of its OFFSET (the
common convention, and what CMU and Blender files expect). CRLF, tabs and blank lines are accepted. Every problem
is a :class:`RigError` naming the file and line.
"""
from __future__ import annotations

import io
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .clip import Clip
from .errors import MAX_VALUE, RigError, bad_number, check_depth, check_numbers, read_file, to_number, to_whole
from .rotation import axis_quat, quat_identity, quat_mul, quat_normalize, quat_to_euler
from .skeleton import Site, Skeleton

_ROT = {"Xrotation": "X", "Yrotation": "Y", "Zrotation": "Z"}
_POS = {"Xposition": 0, "Yposition": 1, "Zposition": 2}
DEFAULT_ROOT_CHANNELS = ("Xposition", "Yposition", "Zposition", "Zrotation", "Yrotation", "Xrotation")
DEFAULT_JOINT_CHANNELS = ("Zrotation", "Yrotation", "Xrotation")
#: shortest frame a file may ask for (1 MHz); anything shorter is a typo or a unit slip, not motion to play
MIN_FRAME_TIME = 1e-6


@dataclass
class _Joint:
    name: str
    parent: int
    offset: tuple
    channels: list = field(default_factory=list)
    line: int = 0
    end_sites: list = field(default_factory=list)


class _Tokens:
    """Whitespace tokens with their line numbers; the hierarchy is small, so a plain list is fine."""

    def __init__(self, lines, path):
        self.items = [(tok, n) for n, line in lines for tok in line.split()]
        self.i = 0
        self.path = path

    def next(self, what: str):
        if self.i >= len(self.items):
            last = self.items[-1][1] if self.items else 1
            raise RigError(f"file ends inside the hierarchy (expected {what})", self.path, last)
        tok = self.items[self.i]
        self.i += 1
        return tok

    def expect(self, word: str):
        tok, n = self.next(word)
        if tok != word:
            raise RigError(f"expected {word!r}, found {tok!r}", self.path, n)
        return n

    def number(self, what: str) -> float:
        tok, n = self.next(what)
        try:
            v = to_number(tok)
        except ValueError:
            raise RigError(f"expected a number for {what}, found {tok!r}", self.path, n) from None
        why = bad_number(v)
        if why:
            raise RigError(f"{what}: {why}", self.path, n)
        return v

    def vector(self, what: str) -> tuple:
        return self.number(f"{what} x"), self.number(f"{what} y"), self.number(f"{what} z")

    def integer(self, what: str) -> int:
        tok, n = self.next(what)
        try:
            return to_whole(tok)
        except ValueError:
            raise RigError(f"expected a whole number for {what}, found {tok!r}", self.path, n) from None


def _parse_hierarchy(tk: _Tokens, root: str, line: int) -> list[_Joint]:
    """The joints below ROOT, parents first. Iterative: a stack of open joints, so depth costs no recursion."""
    joints: list[_Joint] = []
    open_: list[int] = []  # indices of the joints whose '}' is still to come

    def begin(name, parent, n):
        tk.expect("{")
        check_depth(len(open_) + 1, f"joint {name}", tk.path, n)
        open_.append(len(joints))
        joints.append(_Joint(name, parent, (0.0, 0.0, 0.0), line=n))

    begin(root, -1, line)
    while open_:
        j = joints[open_[-1]]
        name = j.name
        tok, n = tk.next("'}'")
        if tok == "OFFSET":
            j.offset = tk.vector("OFFSET")
        elif tok == "CHANNELS":
            count = tk.integer("the channel count")
            if not 0 <= count <= 6:
                raise RigError(f"joint {name}: CHANNELS count must be 0..6, got {count}", tk.path, n)
            if j.channels:
                raise RigError(f"joint {name}: a second CHANNELS line", tk.path, n)
            for _ in range(count):
                ch, cn = tk.next(f"{count} channel names")
                if ch not in _ROT and ch not in _POS:
                    if ch in ("JOINT", "End", "}", "OFFSET", "CHANNELS"):
                        raise RigError(f"joint {name}: CHANNELS says {count} but lists {len(j.channels)}",
                                       tk.path, n)
                    raise RigError(f"joint {name}: unknown channel {ch!r} (known: {', '.join([*_POS, *_ROT])})",
                                   tk.path, cn)
                j.channels.append(ch)
            if len(set(j.channels)) != len(j.channels):
                raise RigError(f"joint {name}: a channel is listed twice", tk.path, n)
        elif tok == "JOINT":
            child, cn = tk.next("a joint name")
            begin(child, open_[-1], cn)
        elif tok == "End":
            tk.expect("Site")
            tk.expect("{")
            tk.expect("OFFSET")
            off = tk.vector("End Site OFFSET")
            tk.expect("}")
            j.end_sites.append(off)
        elif tok == "}":
            open_.pop()
        else:
            raise RigError(f"unknown keyword {tok!r} in joint {name}", tk.path, n)
    return joints


def _split_lines(text: str):
    return [(n, line) for n, line in enumerate(text.replace("\r\n", "\n").replace("\r", "\n").split("\n"), 1)]


def read_bvh(path: str | os.PathLike) -> Clip:
    """Read a BVH file into a :class:`Clip` (file's names and units; rotations as quaternions)."""
    return parse_bvh(read_file(path, "file"), Path(path))


def parse_bvh(text: str, path: str | os.PathLike = "<bvh>") -> Clip:
    lines = _split_lines(text)
    motion_at = next((i for i, (_, l) in enumerate(lines) if l.strip() == "MOTION"), None)
    head = lines if motion_at is None else lines[:motion_at]
    tk = _Tokens(head, path)
    if not tk.items:
        raise RigError("empty file, expected HIERARCHY", path, 1)
    tok, n = tk.next("HIERARCHY")
    if tok != "HIERARCHY":
        raise RigError(f"expected HIERARCHY, found {tok!r} (is this a BVH file?)", path, n)
    tok, n = tk.next("ROOT")
    if tok != "ROOT":
        raise RigError(f"expected ROOT, found {tok!r}", path, n)
    name, n = tk.next("the root name")
    joints = _parse_hierarchy(tk, name, n)
    if tk.i < len(tk.items):
        tok, n = tk.items[tk.i]
        raise RigError(f"unexpected {tok!r} after the hierarchy (only one ROOT is supported; MOTION expected)", path, n)
    if motion_at is None:
        raise RigError("no MOTION section", path, lines[-1][0])
    names = [j.name for j in joints]
    if len(set(names)) != len(names):
        dup = next(j for j in joints if names.count(j.name) > 1)
        raise RigError(f"joint name {dup.name!r} is used twice", path, dup.line)

    # MOTION header: "Frames: N" and "Frame Time: t"
    rest = [(n, l) for n, l in lines[motion_at + 1:]]
    hdr = [(n, l) for n, l in rest if l.strip()]
    if len(hdr) < 2:
        raise RigError("MOTION needs 'Frames:' and 'Frame Time:' lines", path, lines[motion_at][0])
    (fn, fl), (tn, tl) = hdr[0], hdr[1]
    frames = _header_number(fl, "Frames:", path, fn, to_whole)
    frame_time = _header_number(tl, "Frame Time:", path, tn, to_number)
    if frames < 0:
        raise RigError(f"Frames must not be negative, got {frames}", path, fn)
    # a motor or a renderer is paced by this: zero, negative, NaN and sub-microsecond frames are refused
    if not MIN_FRAME_TIME <= frame_time <= MAX_VALUE:
        raise RigError(f"Frame Time must be a finite number of seconds of at least {MIN_FRAME_TIME:g}, "
                       f"got {frame_time}", path, tn)
    body = [(n, l) for n, l in rest if n > tn and l.strip()]
    nch = sum(len(j.channels) for j in joints)
    data = _motion_block(body, frames, nch, path, fn)
    return _to_clip(joints, data, 1.0 / frame_time, path)


def _header_number(line, label, path, n, cast):
    s = line.strip()
    if not s.startswith(label):
        raise RigError(f"expected {label!r}, found {s[:30]!r}", path, n)
    try:
        return cast(s[len(label):].strip())
    except ValueError:
        raise RigError(f"{label} needs a number, found {s[len(label):].strip()!r}", path, n) from None


def _motion_block(body, frames, nch, path, frames_line) -> np.ndarray:
    if len(body) != frames:
        last = body[-1][0] if body else frames_line
        if len(body) < frames:
            raise RigError(f"motion rows missing: 'Frames: {frames}' (line {frames_line}) but the file has {len(body)}",
                           path, last)
        raise RigError(f"{len(body) - frames} motion rows beyond 'Frames: {frames}' (line {frames_line})",
                       path, body[frames][0])
    if frames == 0:
        return np.zeros((0, nch))
    data = None
    try:  # fast path: numpy's C parser checks every row's width; the loop below reads what it refuses
        data = np.loadtxt(io.StringIO("\n".join(l for _, l in body)), dtype=np.float64, ndmin=2, comments=None)
    except ValueError:
        pass
    if data is None or data.shape != (frames, nch):
        rows = []
        for n, l in body:
            toks = l.split()
            if len(toks) != nch:
                what = "short" if len(toks) < nch else "long"
                raise RigError(f"motion row is {what}: {len(toks)} values, the hierarchy has {nch} channels",
                               path, n)
            row = []
            for t in toks:
                try:
                    row.append(to_number(t))
                except ValueError:
                    raise RigError(f"motion row has a value that is not a number: {t!r}", path, n) from None
            rows.append(row)
        data = np.array(rows, dtype=np.float64).reshape(frames, nch)
    return check_numbers(data, "motion value", path, lines=[n for n, _ in body])


def _to_clip(joints: list[_Joint], data: np.ndarray, rate: float, path) -> Clip:
    f, jn = data.shape[0], len(joints)
    offsets = np.array([j.offset for j in joints], float)
    centers = offsets.copy()
    for i, j in enumerate(joints):
        if j.parent >= 0:
            centers[i] += centers[j.parent]
    rot = quat_identity(f, jn)
    local_off = np.broadcast_to(offsets, (f, jn, 3)).copy()
    col = 0
    has_pos = np.zeros(jn, bool)
    for i, j in enumerate(joints):
        order = "".join(_ROT[c] for c in j.channels if c in _ROT)
        rcols = [col + k for k, c in enumerate(j.channels) if c in _ROT]
        for k, c in enumerate(j.channels):
            if c in _POS:
                local_off[:, i, _POS[c]] = data[:, col + k]
                has_pos[i] = True
        if order:
            ang = np.radians(data[:, rcols])
            q = axis_quat("XYZ".index(order[0]), ang[:, 0])
            for a in range(1, len(order)):  # up to three single-axis turns, in the listed order
                q = quat_mul(q, axis_quat("XYZ".index(order[a]), ang[:, a]))
            rot[:, i] = q
        col += len(j.channels)
    sites = []
    for i, j in enumerate(joints):
        for k, off in enumerate(j.end_sites):
            sites.append(Site(f"{j.name}_end" + (f"{k + 1}" if k else ""), i, np.array(off, float)))
    skel = Skeleton([j.name for j in joints], [j.parent for j in joints], centers, sites=sites,
                    name=Path(str(path)).stem)
    root = local_off[:, 0].copy()
    keep_offsets = bool(has_pos[1:].any())
    layout = {j.name: list(j.channels) for j in joints}
    return Clip(skel, quat_normalize(rot), root, rate, local_off if keep_offsets else None,
                {"bvh_channels": layout, "source": str(path)})


# --- writing -------------------------------------------------------------------------------------------------
def write_bvh(clip: Clip, path: str | os.PathLike, channels: dict[str, list[str]] | None = None) -> None:
    """Write a clip as BVH. The channel layout is ``channels`` if given, else the one the clip was read with,
    else 6 channels (position + ZYX) on the root and ZYX on every other joint (plus position channels on
    joints whose offsets the clip animates)."""
    Path(path).write_text(format_bvh(clip, channels))


def format_bvh(clip: Clip, channels: dict[str, list[str]] | None = None) -> str:
    skel = clip.skeleton
    layout = channels or clip.meta.get("bvh_channels") or {}
    animated = np.zeros(len(skel), bool)
    if clip.offsets is not None:
        animated = np.any(np.abs(clip.offsets - skel.offsets[None]) > 1e-12, axis=(0, 2))
    chans = []
    for i, name in enumerate(skel.names):
        c = layout.get(name)
        if c is None:
            if i == 0:
                c = list(DEFAULT_ROOT_CHANNELS)
            elif animated[i]:
                c = list(DEFAULT_ROOT_CHANNELS)
            else:
                c = list(DEFAULT_JOINT_CHANNELS)
        chans.append(c)
    out = io.StringIO()
    out.write("HIERARCHY\n")
    bad = next((n for n in skel.names if len(n.split()) != 1 or n != n.strip() or n in ("{", "}")), None)
    if bad is not None:  # BVH names are single tokens: writing this one would make a file no reader parses
        raise RigError(f"joint name {bad!r} cannot be written to BVH (it must be one word without spaces)")
    has_children = np.bincount(skel.parents[1:], minlength=len(skel)) > 0
    site_of = {}
    for s in skel.sites:
        site_of.setdefault(s.joint, []).append(s)
    offsets = skel.offsets
    order: list[int] = []
    for i, depth, entering in skel.walk():
        pad = "\t" * depth
        if entering:
            order.append(i)
            kw = "ROOT" if i == 0 else "JOINT"
            o = offsets[i]
            out.write(f"{pad}{kw} {skel.names[i]}\n{pad}{{\n")
            out.write(f"{pad}\tOFFSET {o[0]:.9g} {o[1]:.9g} {o[2]:.9g}\n")
            out.write(f"{pad}\tCHANNELS {len(chans[i])} {' '.join(chans[i])}\n")
            continue
        ends = site_of.get(i, [])
        if not has_children[i] and not ends:
            ends = [Site("end", i, np.zeros(3))]
        for s in ends:
            e = s.offset
            out.write(f"{pad}\tEnd Site\n{pad}\t{{\n{pad}\t\tOFFSET {e[0]:.9g} {e[1]:.9g} {e[2]:.9g}\n{pad}\t}}\n")
        out.write(f"{pad}}}\n")
    f = clip.frames
    out.write(f"MOTION\nFrames: {f}\nFrame Time: {1.0 / clip.rate:.9g}\n")
    if f:
        out.write(_format_motion(clip, chans, order))
    return out.getvalue()


def _format_motion(clip: Clip, chans, order: list[int]) -> str:
    """Motion rows in the hierarchy's depth-first channel order."""
    skel = clip.skeleton
    f = clip.frames
    local_off = np.broadcast_to(skel.offsets, (f, len(skel), 3)).copy() if clip.offsets is None else clip.offsets
    local_off = local_off.copy()
    local_off[:, 0] = clip.root_position
    cols = []
    for i in order:
        c = chans[i]
        axes = "".join(_ROT[x] for x in c if x in _ROT)
        if len(axes) == 3:
            ang = np.degrees(quat_to_euler(clip.rotations[:, i], axes))
        elif axes:
            # fewer than three rotation channels can only carry rotations about those axes
            ang = np.degrees(_partial_euler(clip.rotations[:, i], axes))
        k = 0
        for x in c:
            if x in _ROT:
                cols.append(ang[:, k])
                k += 1
            else:
                cols.append(local_off[:, i, _POS[x]])
    data = np.stack(cols, axis=1) if cols else np.zeros((f, 0))
    buf = io.StringIO()
    np.savetxt(buf, data, fmt="%.9f")
    return buf.getvalue()


def _partial_euler(q, order: str) -> np.ndarray:
    full = order + "".join(a for a in "XYZ" if a not in order)
    return quat_to_euler(q, full[:3])[:, : len(order)]
