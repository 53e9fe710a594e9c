"""Body files by extension: .bvh (skeleton + motion), .x3d (H-Anim X3D skeleton and skin), .xml (seed format)."""
from __future__ import annotations

import os
from pathlib import Path

from .bvh import read_bvh, write_bvh
from .clip import Clip
from .errors import RigError
from .seedxml import read_seed_xml, write_seed_xml
from .skeleton import Skeleton
from .x3d import read_x3d, write_x3d

SKELETON_FORMATS = (".bvh", ".x3d", ".xml")


def _ext(path) -> str:
    ext = Path(path).suffix.lower()
    if ext not in SKELETON_FORMATS:
        raise RigError(f"unknown file type {ext or '(none)'!r}; use one of {', '.join(SKELETON_FORMATS)}", path)
    return ext


def read_skeleton(path: str | os.PathLike) -> Skeleton:
    ext = _ext(path)
    if ext == ".bvh":
        return read_bvh(path).skeleton
    return read_x3d(path) if ext == ".x3d" else read_seed_xml(path)


def read_clip(path: str | os.PathLike) -> Clip:
    """A clip from a motion file, or the rest pose (one frame) of a skeleton-only file."""
    ext = _ext(path)
    if ext == ".bvh":
        return read_bvh(path)
    return Clip.rest(read_skeleton(path))


def write_clip(clip: Clip, path: str | os.PathLike) -> None:
    """Write as far as the format holds it: BVH keeps the motion, X3D and XML keep the skeleton."""
    ext = _ext(path)
    if ext == ".bvh":
        write_bvh(clip, path)
    elif ext == ".x3d":
        write_x3d(clip.skeleton, path)
    else:
        write_seed_xml(clip.skeleton, path)
