"""Up axes: files written Z-up (Blender, many DCC exports) turned into the H-Anim frame (+Y up, +Z forward).

Blender's character stands along +Z and faces -Y with its left at +X; turning the world -90 degrees about X maps
(x, y, z) -> (x, z, -y), which puts up on +Y and the face on +Z and keeps the left on +X. A clip is turned by
turning its rest centres, offsets and root path, and conjugating every local rotation (a BVH joint's local frame
at rest is the world frame, so a turned world turns each local rotation the same way).
"""
from __future__ import annotations

import numpy as np

from .clip import Clip
from .errors import RigError
from .rotation import matrix_to_quat, quat_to_matrix
from .skeleton import Site, Skeleton

#: world rotation taking a Z-up file's axes onto the H-Anim frame
Z_UP_TO_Y_UP = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])


def detect_up(skeleton: Skeleton) -> str:
    """"y" or "z": the axis along which the rest skeleton is taller (its sites included).

    X is never up: a T-pose is wider than it is tall, so only Y and Z are compared."""
    pts = np.vstack([skeleton.centers, skeleton.site_positions()])
    ext = pts.max(axis=0) - pts.min(axis=0)
    return "z" if ext[2] > ext[1] else "y"


def to_y_up(clip: Clip, up: str = "auto") -> tuple[Clip, str]:
    """The clip in a +Y-up world, and the up axis it was read as ("y" or "z"). ``up`` is "y", "z" or "auto"."""
    if up not in ("auto", "y", "z"):
        raise RigError(f"up axis must be auto, y or z, got {up!r}")
    axis = detect_up(clip.skeleton) if up == "auto" else up
    if axis == "y":
        return clip, axis
    r = Z_UP_TO_Y_UP
    s = clip.skeleton
    skel = Skeleton(list(s.names), s.parents.copy(), s.centers @ r.T, s.lower.copy(), s.upper.copy(),
                    list(s.segments), [Site(t.name, t.joint, r @ t.offset) for t in s.sites], s.name)
    rot = matrix_to_quat(r @ quat_to_matrix(clip.rotations) @ r.T)
    off = None if clip.offsets is None else clip.offsets @ r.T
    return Clip(skel, rot, clip.root_position @ r.T, clip.rate, off, dict(clip.meta)), axis
