"""A skin: a triangle mesh bound to skeleton joints with at most four weights per vertex (seed 7.5.3).

A skin carries the skeleton it was bound to (its rest pose is the bind pose). It can be driven by a clip of that
skeleton directly, or by a clip of another skeleton whose joints share H-Anim names: see :meth:`Skin.matrices`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import RigError
from .fk import world_rotations_translations
from .skeleton import Skeleton


@dataclass
class Skin:
    """vertices (V, 3) rest positions in the skeleton's frame and units; faces (T, 3) vertex indices;
    joints (V, 4) joint indices into the skeleton; weights (V, 4), each row summing to 1 (unused slots 0).

    skeleton      the skeleton bound to (rest = bind pose); None for a bare mesh
    inverse_bind  (J, 4, 4) world -> joint-local transforms at bind; default the inverse of each rest centre
    parts         (V,) body part of each vertex: the joint it was first bound to (seed 7.5.3.2 step 1), or -1
    muscles       action lines bound to this skin (rig.muscle.MuscleLayer) or None
    normals       (V, 3) unit rest normals, or None to derive them from the faces
    """

    vertices: np.ndarray
    faces: np.ndarray
    joints: np.ndarray
    weights: np.ndarray
    skeleton: Skeleton | None = None
    inverse_bind: np.ndarray | None = None
    parts: np.ndarray | None = None
    muscles: object = None
    name: str = "skin"
    meta: dict = field(default_factory=dict)
    normals: np.ndarray | None = None

    def __post_init__(self):
        self.vertices = np.asarray(self.vertices, np.float64).reshape(-1, 3)
        self.faces = np.asarray(self.faces, np.int64).reshape(-1, 3)
        v = len(self.vertices)
        self.joints = np.asarray(self.joints, np.int64).reshape(v, 4)
        self.weights = np.asarray(self.weights, np.float64).reshape(v, 4)
        if len(self.faces) and (self.faces.min() < 0 or self.faces.max() >= v):
            raise RigError("skin faces index vertices that do not exist")
        if self.skeleton is not None:
            j = len(self.skeleton)
            if v and (self.joints.min() < 0 or self.joints.max() >= j):
                raise RigError(f"skin weights name joints outside the {j}-joint skeleton")
            if self.inverse_bind is None:
                ib = np.broadcast_to(np.eye(4), (j, 4, 4)).copy()
                ib[:, :3, 3] = -self.skeleton.centers
                self.inverse_bind = ib
            self.inverse_bind = np.asarray(self.inverse_bind, float).reshape(j, 4, 4)
        if self.parts is not None:
            self.parts = np.asarray(self.parts, np.int64).reshape(v)
        if self.normals is not None:
            self.normals = np.asarray(self.normals, np.float64).reshape(v, 3)

    @classmethod
    def from_influences(cls, vertices, faces, influences: list[dict[int, float]], **kw) -> "Skin":
        """Build from per-vertex {joint: weight}; keeps the four largest weights and renormalises."""
        v = len(vertices)
        joints = np.zeros((v, 4), np.int64)
        weights = np.zeros((v, 4))
        for i, inf in enumerate(influences):
            top = sorted(inf.items(), key=lambda kv: -kv[1])[:4]
            for k, (j, w) in enumerate(top):
                joints[i, k], weights[i, k] = j, w
        s = weights.sum(axis=1, keepdims=True)
        weights = np.divide(weights, s, out=np.zeros_like(weights), where=s > 0)
        return cls(vertices, faces, joints, weights, **kw)

    def rest_normals(self) -> np.ndarray:
        """(V, 3) unit normals at rest: the mesh's own, else area-weighted from the faces."""
        if self.normals is not None:
            return self.normals
        from .skinning import vertex_normals
        return vertex_normals(self.vertices, self.faces)

    @property
    def unattached(self) -> np.ndarray:
        """Indices of vertices bound to no joint (all weights zero): the holes seed 7.5.3.2 warns about."""
        return np.flatnonzero(self.weights.sum(axis=1) <= 0)

    # --- driving --------------------------------------------------------------------------------------------
    def matrices(self, skeleton: Skeleton, rotations, root_position=None, offsets=None) -> np.ndarray:
        """Skinning matrices (F, J_skin, 4, 4) for F frames of ``skeleton``'s local rotations (F, J, 4).

        When ``skeleton`` is the skin's own, this is world @ inverse bind. Otherwise joints are matched by name
        (H-Anim 1.x aliases included): each matched joint takes the driving joint's world rotation, corrected by
        the rest-pose difference of its bone direction (an arms-down clip drives a T-pose mesh correctly);
        unmatched skin joints follow their parent. The root moves by the driver's root displacement scaled by
        the ratio of hip heights."""
        if self.skeleton is None:
            raise RigError(f"skin {self.name!r} is not bound to a skeleton")
        if _same_skeleton(skeleton, self.skeleton):
            wr, wt = world_rotations_translations(skeleton, rotations, root_position, offsets)
        else:
            wr, wt = _drive(self.skeleton, skeleton, rotations, root_position, offsets)
        world = np.zeros(wr.shape[:2] + (4, 4))
        world[..., :3, :3] = wr
        world[..., :3, 3] = wt
        world[..., 3, 3] = 1.0
        return world @ self.inverse_bind

    def rest_matrices(self) -> np.ndarray:
        """Skinning matrices (1, J, 4, 4) of the bind pose (they leave the mesh where it is)."""
        world = np.linalg.inv(self.inverse_bind)
        return (world @ self.inverse_bind)[None]


def _same_skeleton(a: Skeleton, b: Skeleton) -> bool:
    return a is b or (a.names == b.names and np.array_equal(a.parents, b.parents)
                      and np.allclose(a.centers, b.centers))


def _rotation_between(a, b) -> np.ndarray:
    """Smallest rotation (3, 3) turning unit vector a onto unit vector b."""
    v = np.cross(a, b)
    c = float(np.dot(a, b))
    if c < -1 + 1e-9:  # opposite: any perpendicular axis
        axis = np.cross(a, [1.0, 0, 0]) if abs(a[0]) < 0.9 else np.cross(a, [0, 1.0, 0])
        axis /= np.linalg.norm(axis)
        return 2 * np.outer(axis, axis) - np.eye(3)
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1 + c)


def _match(target: Skeleton, driver: Skeleton) -> np.ndarray:
    """For each target joint the index of the same-named driver joint, or -1."""
    return np.array([driver._lookup(n) if n in driver else -1 for n in target.names], np.int64)


def _drive(target: Skeleton, driver: Skeleton, rotations, root_position, offsets):
    """World rotations (F, Jt, 3, 3) and positions (F, Jt, 3) of ``target`` following ``driver``'s motion."""
    dwr, dwt = world_rotations_translations(driver, rotations, root_position, offsets)
    f = dwr.shape[0]
    match = _match(target, driver)
    if match[0] < 0 and 0 not in match:
        match[0] = 0  # roots drive roots whatever they are called
    if np.all(match < 0):
        raise RigError(f"skeleton {driver.name!r} shares no joint names with the skin's skeleton {target.name!r}")
    jt = len(target)
    # rest-pose correction per matched joint: turn the skin's bone direction onto the driver's
    corr = np.broadcast_to(np.eye(3), (jt, 3, 3)).copy()
    for i in range(jt):
        p = target.parents[i]
        if p >= 0:
            corr[i] = corr[p]
        if match[i] < 0:
            continue
        child = _matched_descendant(target, match, i)
        if child is None or i == 0:
            continue
        a = target.centers[child] - target.centers[i]
        b = driver.centers[match[child]] - driver.centers[match[i]]
        if np.linalg.norm(a) > 1e-9 and np.linalg.norm(b) > 1e-9:
            corr[i] = _rotation_between(a / np.linalg.norm(a), b / np.linalg.norm(b))
    # the world rotation of a skin joint: driver world @ correction (matched) or its parent's (unmatched)
    wr = np.empty((f, jt, 3, 3))
    wt = np.empty((f, jt, 3))
    both = np.flatnonzero(match >= 0)  # measure both bodies on the joints they share, like with like
    scale = _hip_height(target, both) / max(_hip_height(driver, match[both]), 1e-9)
    if match[0] >= 0:
        r0 = match[0]
        wr[:, 0] = dwr[:, r0] @ corr[0]
    else:  # a root of the skin's own (above the driver's root, which drives a joint below it): carried along
        r0 = 0
        wr[:, 0] = np.eye(3)
    wt[:, 0] = target.centers[0] + scale * (dwt[:, r0] - driver.centers[r0])
    off = target.offsets
    for i in range(1, jt):
        p = target.parents[i]
        wr[:, i] = dwr[:, match[i]] @ corr[i] if match[i] >= 0 else wr[:, p]
        wt[:, i] = wt[:, p] + np.einsum("fab,b->fa", wr[:, p], off[i])
    return wr, wt


def _matched_descendant(skel: Skeleton, match, i):
    """The nearest matched descendant of joint i along the main line of the body (midline joints prefer
    midline children, a side prefers its own side), or None."""
    side = skel.names[i][:2] if skel.names[i][:2] in ("l_", "r_") else ""
    frontier = list(np.flatnonzero(skel.parents == i))
    found = []
    while frontier and not found:
        nxt = []
        for c in frontier:
            (found if match[c] >= 0 else nxt).append(c)
        frontier = [g for c in nxt for g in np.flatnonzero(skel.parents == c)]
    if not found:
        return None
    same = [c for c in found if (skel.names[c][:2] in ("l_", "r_")) == bool(side)]
    return int((same or found)[0])


def _hip_height(skel: Skeleton, among) -> float:
    """Height of the hips above the lowest of the joints ``among`` (the whole body height without hips)."""
    low = skel.centers[np.asarray(among), 1].min()
    for name in ("l_hip", "r_hip"):
        if name in skel:
            return float(skel.centers[skel.index(name)][1] - low)
    return float(skel.height) or 1.0
