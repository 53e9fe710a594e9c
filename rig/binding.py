"""Binding a skin to a skeleton, the seed's multistep attachment (7.5.3.2).

1. Parts: every vertex belongs to a body part and is bound to that part's joint (the left thigh to the left hip).
   Parts come with the mesh (the default skin knows which capsule made each vertex) or are taken from the nearest
   bone within ``reach``.
2. Highly movable joints: a vertex closer to joint j than j's threshold (of a part at most two joints from j) is
   bound to j too (or, in j's own part, to j's parent), with a weight that falls inversely with its distance to
   j: 1/2 on the joint's own surface (so both sides of the crease agree) down to 0 at the threshold,
   ``w = (1/d - 1/t) / (1/r - 1/t) / 2``.
3. Holes: vertices step 1 could not place are reported and bound to their nearest bone (the automatic stand-in
   for the seed's manual correction). At most four weights per vertex are kept, renormalised to sum 1.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import RigError
from .skeleton import Skeleton

#: a joint moving through at least this range (rad, about its freest axis) is "highly movable"
MOVABLE_RANGE = np.radians(40)


@dataclass
class BindReport:
    """What binding did: ``unattached`` vertices step 1 left without a part (then fixed by the fallback),
    ``blended`` how many vertices ended with two or more joints, ``thresholds`` (m) per movable joint name."""

    unattached: np.ndarray
    blended: int
    thresholds: dict = field(default_factory=dict)

    def __str__(self) -> str:
        return (f"{self.blended} vertices blended across joints; {len(self.unattached)} unattached vertices "
                f"fixed by nearest-bone fallback")


def bone_segments(skel: Skeleton):
    """Segments (owner joint, start, end) of every bone: joint -> each child, and joint -> each site."""
    segs = []
    for c in range(1, len(skel)):
        segs.append((int(skel.parents[c]), skel.centers[skel.parents[c]], skel.centers[c]))
    for s in skel.sites:
        segs.append((s.joint, skel.centers[s.joint], skel.centers[s.joint] + s.offset))
    for j in range(len(skel)):  # a leaf with no site still owns a point
        if not any(o == j for o, _, _ in segs):
            segs.append((j, skel.centers[j], skel.centers[j]))
    return segs


def _segment_distance(p, a, b):
    ab = b - a
    ll = float(ab @ ab)
    t = np.zeros(len(p)) if ll < 1e-18 else np.clip((p - a) @ ab / ll, 0, 1)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=1)


def part_distances(vertices, skel: Skeleton) -> np.ndarray:
    """(V, J) distance of each vertex to the nearest bone owned by each joint (inf where a joint owns none)."""
    d = np.full((len(vertices), len(skel)), np.inf)
    for owner, a, b in bone_segments(skel):
        d[:, owner] = np.minimum(d[:, owner], _segment_distance(vertices, a, b))
    return d


def movable_joints(skel: Skeleton) -> np.ndarray:
    """Indices of the non-root joints whose freest axis has at least :data:`MOVABLE_RANGE` of travel."""
    rng = np.max(skel.upper - skel.lower, axis=1)
    return np.flatnonzero((rng >= MOVABLE_RANGE) & (np.arange(len(skel)) > 0))


def _hops(skel: Skeleton) -> np.ndarray:
    """(J, J) number of bones between every two joints."""
    j = len(skel)
    d = np.full((j, j), j + 1)
    np.fill_diagonal(d, 0)
    c = np.arange(1, j)
    d[c, skel.parents[c]] = d[skel.parents[c], c] = 1
    for k in range(j):
        d = np.minimum(d, d[:, k:k + 1] + d[k:k + 1, :])
    return d


def _longest_bone(skel: Skeleton, j: int) -> float:
    p = skel.parents[j]
    lens = [np.linalg.norm(skel.centers[j] - skel.centers[p])]
    lens += [np.linalg.norm(skel.centers[c] - skel.centers[j]) for c in np.flatnonzero(skel.parents == j)]
    return float(max(lens))


def _threshold(skel: Skeleton, j: int, radius: float) -> float:
    p = skel.parents[j]
    lens = [np.linalg.norm(skel.centers[j] - skel.centers[p])]
    lens += [np.linalg.norm(skel.centers[c] - skel.centers[j]) for c in np.flatnonzero(skel.parents == j)]
    lens += [np.linalg.norm(s.offset) for s in skel.sites if s.joint == j]
    lens = [x for x in lens if x > 1e-9] or [radius]
    return float(min(max(0.45 * min(lens), 2.0 * radius), max(0.6 * max(lens), 2.0 * radius)))


def bind(skin, reach: float | None = None, thresholds: dict | None = None) -> BindReport:
    """Bind ``skin`` (a :class:`rig.skin.Skin` with a skeleton) in place and report what happened.

    reach       step 1 leaves vertices farther than this (m) from every bone unattached; default 0.25 x height
    thresholds  {joint name: metres} overrides the automatic per-joint distance thresholds of step 2
    """
    skel = skin.skeleton
    if skel is None:
        raise RigError("a skin needs a skeleton to be bound to")
    v = skin.vertices
    nv, nj = len(v), len(skel)
    dist = part_distances(v, skel)
    reach = 0.25 * max(skel.height, 1e-6) if reach is None else float(reach)
    # step 1: parts
    if skin.parts is not None:
        parts = skin.parts.copy()
    else:
        parts = np.argmin(dist, axis=1)
        parts[dist[np.arange(nv), parts] > reach] = -1
    unattached = np.flatnonzero(parts < 0)
    # step 3 (done first so step 2 sees every vertex): the nearest-bone fallback for holes
    if len(unattached):
        parts[unattached] = np.argmin(dist[unattached], axis=1)
    w = np.zeros((nv, nj))
    w[np.arange(nv), parts] = 1.0
    # step 2: blend across each highly movable joint
    used = {}
    hops = _hops(skel)
    for j in movable_joints(skel):
        p = int(skel.parents[j])
        # the two parts the joint connects set its radius; any part up to two joints away may be blended in
        # (LOA 1 trunk vertices of the root part reach the hip), never a far one (a hand hanging by the hip)
        own = np.flatnonzero((parts == j) | (parts == p))
        if len(own) == 0:
            continue
        dj = np.linalg.norm(v[own] - skel.centers[j], axis=1)
        local = dj < _longest_bone(skel, j)  # the body around this joint, not stray far-off vertices
        if not np.any(local):
            continue
        radius = float(np.percentile(dj[local], 2))
        near = np.flatnonzero(hops[j, parts] <= 2)
        dj = np.linalg.norm(v[near] - skel.centers[j], axis=1)
        t = float(thresholds[skel.names[j]]) if thresholds and skel.names[j] in thresholds else \
            _threshold(skel, j, radius)
        if t <= radius:
            continue
        used[skel.names[j]] = round(t, 4)
        dj = np.maximum(dj, radius)
        share = np.clip(0.5 * (1 / dj - 1 / t) / (1 / radius - 1 / t), 0.0, 0.5)
        other = np.where(parts[near] == j, p, j)
        w[near, other] += share
        w[near, parts[near]] -= share
    w = np.maximum(w, 0)
    # at most four influences, renormalised
    top = np.argsort(-w, axis=1)[:, :4]
    tw = np.take_along_axis(w, top, axis=1)
    tw /= tw.sum(axis=1, keepdims=True)
    top[tw <= 0] = 0
    skin.joints, skin.weights, skin.parts = top.astype(np.int64), tw, parts
    return BindReport(unattached, int(np.sum(np.count_nonzero(tw > 1e-6, axis=1) >= 2)), used)


def fill_unattached(skin) -> np.ndarray:
    """Bind the vertices of an imported skin that carry no weight to their nearest bone, leaving every other
    weight as it came; returns the indices fixed (the holes, reported to the user)."""
    holes = skin.unattached
    if len(holes) and skin.skeleton is not None:
        d = part_distances(skin.vertices[holes], skin.skeleton)
        skin.joints[holes] = 0
        skin.weights[holes] = 0.0
        skin.joints[holes, 0] = np.argmin(d, axis=1)
        skin.weights[holes, 0] = 1.0
    return holes
