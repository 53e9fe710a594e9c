"""Keyframes out of dense motion, with a bound on what the in-betweens get wrong (seed 7.3.3-7.3.4).

:func:`extract_keyframes` keeps the first and last frame, reconstructs the clip from its keys with the rig's
Kochanek-Bartels splines (:meth:`rig.clip.Clip.from_keyframes`), and, Douglas-Peucker style, adds the worst frame
of every section that misses the bound by much (at least half the worst miss), until no frame misses it. The error is the largest geodesic angle, over every joint
and frame, between a frame's rotation and its reconstruction (and, when bounded, the root's distance). Every frame
a key reconstructs exactly, so the search always ends.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rig.clip import Clip
from rig.interpolate import kochanek_bartels
from rig.rotation import quat_angle

from .errors import RetargetError


@dataclass
class Keyframes:
    frames: np.ndarray          # (K,) frame indices of the keys, increasing, first and last included
    times: np.ndarray           # (K,) s
    error: float                # rad, the largest geodesic angle between the clip and ``clip``
    root_error: float           # the largest root distance, in the clip's units
    clip: Clip                  # the reconstruction from the keys, at the clip's rate and length

    def as_dict(self) -> dict:
        return {"keys": len(self.frames), "frames": self.clip.frames, "rate": self.clip.rate,
                "max_error_rad": float(self.error), "max_root_error": float(self.root_error),
                "key_frames": self.frames.tolist(), "key_times": np.round(self.times, 6).tolist()}


def reconstruct(clip: Clip, frames) -> Clip:
    """The clip rebuilt from the frames ``frames`` (increasing, first and last included) as keys."""
    k = np.asarray(frames, int)
    t = clip.times
    out = Clip.from_keyframes(clip.skeleton, t[k], clip.rotations[k], clip.root_position[k], clip.rate)
    if clip.offsets is not None:   # per-frame bone offsets (BVH position channels) follow the same spline
        j = len(clip.skeleton)
        out.offsets = kochanek_bartels(t[k], clip.offsets[k].reshape(len(k), -1), t).reshape(-1, j, 3)
    out.meta = dict(clip.meta)     # the file's channel layout and units, for a faithful write-back
    return out


def extract_keyframes(clip: Clip, max_error: float, max_root_error: float | None = None) -> Keyframes:
    """The keys of ``clip`` whose reconstruction stays within ``max_error`` rad on every joint of every frame (and
    within ``max_root_error`` of the root's path, in the clip's units, when given)."""
    if not max_error > 0:
        raise RetargetError(f"the error bound must be a positive angle in radians, got {max_error}")
    if max_root_error is not None and not max_root_error > 0:
        raise RetargetError(f"the root's error bound must be a positive distance, got {max_root_error}")
    n = clip.frames
    keys = np.array(sorted({0, n - 1}))
    while True:
        out = reconstruct(clip, keys) if n > 1 else clip
        err = quat_angle(out.rotations, clip.rotations).max(axis=1)                     # (F,) rad
        root = np.linalg.norm(out.root_position - clip.root_position, axis=1)           # (F,)
        # one badness per frame: the share of its bound it uses, so the two bounds weigh alike
        bad = err / max_error if max_root_error is None else np.maximum(err / max_error, root / max_root_error)
        if bad.max() <= 1.0:
            break
        # the worst frame of each section that misses by at least half the worst miss: nearly the greedy choice
        # (a key also moves its neighbours' tangents, so far smaller misses may vanish with it), in few rounds
        cut = max(1.0, 0.5 * bad.max())
        worst = [s0 + int(np.argmax(bad[s0:s1])) for s0, s1 in zip(keys[:-1], keys[1:])
                 if s1 - s0 > 1 and bad[s0:s1].max() > cut]
        keys = np.union1d(keys, worst)
    return Keyframes(keys, clip.times[keys], float(err.max()), float(root.max()), out)
