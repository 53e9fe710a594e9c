"""Forward kinematics, batch-first: F frames of local joint rotations -> world transforms, one pass over joints.

world(j) = world(parent(j)) @ T(offset_j) @ R_j, with the root placed at ``root_position``. The loop runs over
joints (tens), never over frames (thousands): each step is one batched matrix product.
"""
from __future__ import annotations

import numpy as np

from .rotation import quat_to_matrix
from .skeleton import Skeleton


def _as_matrices(rotations, frames_joints: tuple[int, int]) -> np.ndarray:
    r = np.asarray(rotations, float)
    if r.shape[-1] == 4:
        r = quat_to_matrix(r)
    if r.shape[-2:] != (3, 3):
        raise ValueError(f"rotations must be (F, J, 4) quaternions or (F, J, 3, 3) matrices, got {r.shape}")
    return r.reshape(frames_joints + (3, 3))


def world_rotations_translations(skeleton: Skeleton, rotations, root_position=None, offsets=None):
    """World rotations (F, J, 3, 3) and joint positions (F, J, 3).

    rotations      (F, J, 4) unit quaternions (w, x, y, z) or (F, J, 3, 3) matrices, local to each joint
    root_position  (F, 3) world position of the root joint; default its rest centre
    offsets        (F, J, 3) local offsets that replace the rest offsets (BVH position channels); default rest
    A single pose may be passed without the leading F axis; the result then has F = 1.
    """
    r = np.asarray(rotations, float)
    j = len(skeleton)
    single = r.ndim == (2 if r.shape[-1] == 4 else 3)
    if single:
        r = r[None]
    f = r.shape[0]
    # joint-major layout: each joint's batch of frames is contiguous, so every step is one dense matmul
    local = np.ascontiguousarray(np.swapaxes(_as_matrices(r, (f, j)), 0, 1))
    if offsets is None:
        off = np.broadcast_to(skeleton.offsets[:, None, :, None], (j, f, 3, 1))
    else:
        off = np.swapaxes(np.asarray(offsets, float).reshape(f, j, 3), 0, 1)[..., None]
    wr = np.empty((j, f, 3, 3))
    wt = np.empty((j, f, 3, 1))
    wr[0] = local[0]
    wt[0] = off[0] if root_position is None else np.asarray(root_position, float).reshape(f, 3, 1)
    parents = skeleton.parents
    for i in range(1, j):
        p = parents[i]
        np.matmul(wr[p], off[i], out=wt[i])
        wt[i] += wt[p]
        np.matmul(wr[p], local[i], out=wr[i])
    wr = np.swapaxes(wr, 0, 1)
    wt = np.swapaxes(wt[..., 0], 0, 1)
    return wr, wt


def forward_kinematics(skeleton: Skeleton, rotations, root_position=None, offsets=None) -> np.ndarray:
    """World transforms (F, J, 4, 4) of every joint; see :func:`world_rotations_translations` for the inputs."""
    wr, wt = world_rotations_translations(skeleton, rotations, root_position, offsets)
    m = np.zeros(wr.shape[:2] + (4, 4))
    m[..., :3, :3] = wr
    m[..., :3, 3] = wt
    m[..., 3, 3] = 1.0
    return m


def joint_positions(skeleton: Skeleton, rotations, root_position=None, offsets=None) -> np.ndarray:
    """World positions (F, J, 3) of every joint."""
    return world_rotations_translations(skeleton, rotations, root_position, offsets)[1]


def site_positions(skeleton: Skeleton, rotations, root_position=None, offsets=None) -> np.ndarray:
    """World positions (F, S, 3) of every site (end effector)."""
    wr, wt = world_rotations_translations(skeleton, rotations, root_position, offsets)
    if not skeleton.sites:
        return np.zeros((wr.shape[0], 0, 3))
    idx = np.array([s.joint for s in skeleton.sites])
    off = np.array([s.offset for s in skeleton.sites])
    return wt[:, idx] + np.einsum("fsab,sb->fsa", wr[:, idx], off)
