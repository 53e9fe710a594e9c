"""Poses and clips: joint rotations stored as unit quaternions (w, x, y, z), which interpolate well (slerp).

A :class:`Clip` is F frames sampled at ``rate`` frames/s. Keyframes at arbitrary times become a clip with
:meth:`Clip.from_keyframes` (Kochanek-Bartels splines through the keys, :mod:`rig.interpolate`). Euler angles convert in and out with any Tait-Bryan order (see :mod:`rig.rotation`).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import fk
from .errors import RigError
from .interpolate import kochanek_bartels, quat_kochanek_bartels
from .rotation import matrix_to_quat, quat_identity, quat_normalize, quat_slerp, quat_to_euler, quat_from_euler
from .skeleton import Skeleton


@dataclass
class Pose:
    """One frame: local rotations (J, 4) and the root's world position (3,), metres."""

    skeleton: Skeleton
    rotations: np.ndarray
    root_position: np.ndarray

    @classmethod
    def rest(cls, skeleton: Skeleton) -> "Pose":
        return cls(skeleton, quat_identity(len(skeleton)), skeleton.centers[0].copy())

    def positions(self) -> np.ndarray:
        """World joint positions (J, 3)."""
        return fk.joint_positions(self.skeleton, self.rotations[None], self.root_position[None])[0]

    def set_euler(self, joint: str, angles, order: str = "XYZ") -> "Pose":
        """Set one joint's local rotation from intrinsic Euler angles (radians); returns self."""
        self.rotations[self.skeleton.index(joint)] = quat_from_euler(angles, order)
        return self


@dataclass
class Clip:
    """F frames of motion on one skeleton.

    rotations      (F, J, 4) local joint rotations, unit quaternions (w, x, y, z)
    root_position  (F, 3) world position of the root joint
    rate           frames per second
    offsets        (F, J, 3) or None: per-frame local offsets (BVH position channels on non-root joints)
    meta           format details kept for a faithful write-back (e.g. BVH channel layout)
    """

    skeleton: Skeleton
    rotations: np.ndarray
    root_position: np.ndarray
    rate: float
    offsets: np.ndarray | None = None
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        j = len(self.skeleton)
        self.rotations = np.asarray(self.rotations, float)
        if self.rotations.ndim != 3 or self.rotations.shape[1:] != (j, 4):
            raise RigError(f"clip rotations must be (F, {j}, 4), got {self.rotations.shape}")
        f = self.rotations.shape[0]
        self.root_position = np.asarray(self.root_position, float).reshape(f, 3)
        if self.offsets is not None:
            self.offsets = np.asarray(self.offsets, float).reshape(f, j, 3)
        if not self.rate > 0:
            raise RigError(f"clip rate must be positive, got {self.rate}")

    @property
    def frames(self) -> int:
        return self.rotations.shape[0]

    @property
    def times(self) -> np.ndarray:
        return np.arange(self.frames) / self.rate

    @property
    def duration(self) -> float:
        return (self.frames - 1) / self.rate if self.frames else 0.0

    def pose(self, k: int) -> Pose:
        if not -self.frames <= k < self.frames:
            raise RigError(f"frame {k} is outside the clip (it has {self.frames} frames)")
        return Pose(self.skeleton, self.rotations[k].copy(), self.root_position[k].copy())

    # --- kinematics -----------------------------------------------------------------------------------------
    def world(self) -> np.ndarray:
        """World transforms (F, J, 4, 4)."""
        return fk.forward_kinematics(self.skeleton, self.rotations, self.root_position, self.offsets)

    def positions(self) -> np.ndarray:
        """World joint positions (F, J, 3)."""
        return fk.joint_positions(self.skeleton, self.rotations, self.root_position, self.offsets)

    def site_positions(self) -> np.ndarray:
        """World site positions (F, S, 3)."""
        return fk.site_positions(self.skeleton, self.rotations, self.root_position, self.offsets)

    # --- conversions ----------------------------------------------------------------------------------------
    def euler(self, order: str = "XYZ") -> np.ndarray:
        """Local rotations as intrinsic Euler angles (F, J, 3), radians."""
        return quat_to_euler(self.rotations, order)

    @classmethod
    def from_euler(cls, skeleton: Skeleton, angles, order: str = "XYZ", root_position=None, rate: float = 30.0,
                   **kw) -> "Clip":
        """Build a clip from intrinsic Euler angles (F, J, 3) in radians."""
        angles = np.asarray(angles, float)
        q = quat_from_euler(angles, order)
        if root_position is None:
            root_position = np.broadcast_to(skeleton.centers[0], (angles.shape[0], 3))
        return cls(skeleton, q, root_position, rate, **kw)

    @classmethod
    def from_matrices(cls, skeleton: Skeleton, matrices, root_position, rate: float, **kw) -> "Clip":
        return cls(skeleton, matrix_to_quat(matrices), root_position, rate, **kw)

    @classmethod
    def rest(cls, skeleton: Skeleton, frames: int = 1, rate: float = 30.0) -> "Clip":
        return cls(skeleton, quat_identity(frames, len(skeleton)),
                   np.broadcast_to(skeleton.centers[0], (frames, 3)).copy(), rate)

    # --- time -----------------------------------------------------------------------------------------------
    def sample(self, t) -> "Clip":
        """The clip at times ``t`` (seconds, (N,)): slerp between neighbouring frames, linear for positions.
        Times outside the clip hold the first or last frame."""
        t = np.atleast_1d(np.asarray(t, float))
        return _interpolate(self.skeleton, self.times, self.rotations, self.root_position, self.offsets, t,
                            self.rate, self.meta)

    def resample(self, rate: float) -> "Clip":
        n = int(np.floor(self.duration * rate + 1e-9)) + 1
        out = self.sample(np.arange(n) / rate)
        out.rate = rate
        return out

    @classmethod
    def from_keyframes(cls, skeleton: Skeleton, times, rotations, root_position, rate: float = 30.0, *,
                       tension=0.0, continuity=0.0, bias=0.0) -> "Clip":
        """Keyframes at increasing ``times`` (K,) s with rotations (K, J, 4) and root positions (K, 3) -> a clip
        sampled at ``rate`` from the first to the last key, through every key.

        Between keys the rotations follow a Kochanek-Bartels spline on the sphere and the root one in space
        (:mod:`rig.interpolate`; tension, continuity and bias scalars or (K,) per key, all zero by default), so
        the angular velocity does not jump at a key as it does with slerp; two keys give slerp and a straight line.
        """
        times = np.asarray(times, float)
        if times.ndim != 1 or len(times) < 1 or np.any(np.diff(times) <= 0):
            raise RigError("keyframe times must be a strictly increasing 1-D sequence")
        n = int(np.floor((times[-1] - times[0]) * rate + 1e-9)) + 1
        t = times[0] + np.arange(n) / rate
        rot, root = np.asarray(rotations, float), np.asarray(root_position, float)
        if len(times) == 1:
            return _interpolate(skeleton, times, rot, root, None, t, rate, {})
        tcb = dict(tension=tension, continuity=continuity, bias=bias)
        return cls(skeleton, quat_kochanek_bartels(times, rot, t, **tcb),
                   kochanek_bartels(times, root.reshape(len(times), 3), t, **tcb), rate)


def _interpolate(skeleton, key_t, rot, root, offsets, t, rate, meta) -> Clip:
    if len(key_t) == 1:
        idx = np.zeros(len(t), int)
        return Clip(skeleton, rot[idx], root[idx], rate, None if offsets is None else offsets[idx], dict(meta))
    t = np.clip(t, key_t[0], key_t[-1])
    i = np.clip(np.searchsorted(key_t, t, side="right") - 1, 0, len(key_t) - 2)
    u = (t - key_t[i]) / (key_t[i + 1] - key_t[i])
    q = quat_slerp(rot[i], rot[i + 1], u[:, None])
    p = root[i] + (root[i + 1] - root[i]) * u[:, None]
    o = None if offsets is None else offsets[i] + (offsets[i + 1] - offsets[i]) * u[:, None, None]
    return Clip(skeleton, quat_normalize(q), p, rate, o, dict(meta))
