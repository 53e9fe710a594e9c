"""Skinning, the numpy reference: linear blend (seed eq 7.1) and dual-quaternion blending.

A skinning matrix of joint j is ``world_j(pose) @ inverse_bind_j``: it carries a rest vertex bound to j to where
j's body part has moved. Linear blend sums the weighted matrices (eq 7.1); blending matrices shrinks the volume
where weights mix across a strong twist (the "candy-wrapper" collapse of seed 7.1.2's 120-degree forearm), which
dual-quaternion skinning avoids by blending rigid motions instead. The GPU path (viewer/shaders) does the same
sums; the tests compare the two.

Shapes: vertices (V, 3) metres, joints/weights (V, 4), matrices (J, 4, 4) or (F, J, 4, 4); results keep the F axis
when one was given.
"""
from __future__ import annotations

import numpy as np

from .errors import RigError
from .rotation import matrix_to_quat, quat_mul, quat_conj, quat_to_matrix


def lbs(vertices, joints, weights, matrices, normals=None):
    """Linear blend skinning. Returns positions (..., V, 3), and normals (..., V, 3) when ``normals`` is given.

    matrices (J, 4, 4) or (F, J, 4, 4) skinning matrices (world @ inverse bind)."""
    m = np.asarray(matrices, float)
    single = m.ndim == 3
    if single:
        m = m[None]
    v = np.asarray(vertices, float)
    w = np.asarray(weights, float)
    j = np.asarray(joints, np.int64)
    f, nj = m.shape[:2]
    # blended 3x4 per vertex, sum_k w_k M[j_k], as 12 numbers a row: one gather and one small contraction
    m12 = m[:, :, :3, :].reshape(f, nj, 12)
    blend = np.einsum("vk,fvkc->fvc", w, m12[:, j]).reshape(f, len(v), 3, 4)
    vh = np.concatenate([v, np.ones((len(v), 1))], axis=1)
    pos = (blend @ vh[:, :, None])[..., 0]
    out = pos[0] if single else pos
    if normals is None:
        return out
    n = (blend[..., :3] @ np.asarray(normals, float)[:, :, None])[..., 0]
    n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-12)
    return out, (n[0] if single else n)


def matrices_to_dual_quats(matrices) -> np.ndarray:
    """Rigid 4x4 transforms (..., 4, 4) -> unit dual quaternions (..., 8): real part (w,x,y,z), dual part (w,x,y,z).

    Scale in the matrices is not representable and raises RigError."""
    m = np.asarray(matrices, float)
    r = m[..., :3, :3]
    det = np.linalg.det(r)
    if np.any(np.abs(det - 1.0) > 1e-4):
        raise RigError("dual-quaternion skinning needs rigid bone transforms (no scale or shear)")
    qr = matrix_to_quat(r)
    t = np.concatenate([np.zeros(m.shape[:-2] + (1,)), m[..., :3, 3]], axis=-1)
    qd = 0.5 * quat_mul(t, qr)
    return np.concatenate([qr, qd], axis=-1)


def dqs(vertices, joints, weights, matrices, normals=None):
    """Dual-quaternion skinning (Kavan et al. 2007): blend unit dual quaternions, renormalise, apply.

    Same inputs and outputs as :func:`lbs`. Quaternions are flipped into the hemisphere of each vertex's first
    influence before blending, so q and -q (the same rotation) never cancel."""
    m = np.asarray(matrices, float)
    single = m.ndim == 3
    if single:
        m = m[None]
    dq = matrices_to_dual_quats(m)                                  # (F, J, 8)
    j = np.asarray(joints, np.int64)
    w = np.asarray(weights, float)
    d = dq[:, j]                                                    # (F, V, 4, 8)
    sign = np.sign(np.sum(d[..., :4] * d[:, :, :1, :4], axis=-1))  # (F, V, 4)
    sign[sign == 0] = 1.0
    b = np.einsum("vk,fvk,fvkc->fvc", w, sign, d)
    norm = np.linalg.norm(b[..., :4], axis=-1, keepdims=True)
    b /= np.maximum(norm, 1e-12)
    qr, qd = b[..., :4], b[..., 4:]
    rot = quat_to_matrix(qr)                                       # (F, V, 3, 3)
    t = 2.0 * quat_mul(qd, quat_conj(qr))[..., 1:]
    pos = np.einsum("fvab,vb->fva", rot, np.asarray(vertices, float)) + t
    out = pos[0] if single else pos
    if normals is None:
        return out
    n = np.einsum("fvab,vb->fva", rot, np.asarray(normals, float))
    return out, (n[0] if single else n)


def skin_vertices(skin, matrices, method: str = "lbs", normals: bool = False, vertices=None):
    """Skin a :class:`rig.skin.Skin` with skinning matrices; ``method`` is "lbs" or "dqs".

    ``vertices`` replaces the rest positions (a muscle-deformed rest mesh, (V, 3) or (F, V, 3) is not allowed:
    pass one frame at a time for per-frame rest deformations)."""
    fn = {"lbs": lbs, "dqs": dqs}.get(method)
    if fn is None:
        raise RigError(f"unknown skinning method {method!r} (lbs or dqs)")
    v = skin.vertices if vertices is None else vertices
    if normals:
        return fn(v, skin.joints, skin.weights, matrices, skin.rest_normals())
    return fn(v, skin.joints, skin.weights, matrices)


def vertex_normals(vertices, faces) -> np.ndarray:
    """Area-weighted unit vertex normals (V, 3) of a triangle mesh; faces wind counter-clockwise seen from outside."""
    v = np.asarray(vertices, float)
    f = np.asarray(faces, np.int64)
    fn = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    n = np.zeros_like(v)
    for k in range(3):
        np.add.at(n, f[:, k], fn)
    return n / np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-12)
