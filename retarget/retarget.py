"""Retargeting: motion captured on one body (a puppet arm, a BVH file) replayed on another with other proportions.

Two stages, both batch-first over frames:
1. Joint space. Source joints are matched to target joints through H-Anim names (rig.namemaps), and each matched
   joint's world rotation is carried over, corrected by the rotation between the two bodies' rest bone directions,
   so a T-pose capture drives an arms-down H-Anim body correctly. Unmatched target joints keep their rest rotation.
2. Task space (optional, per limb). The end joint (wrist, ankle) is moved to the source's end position relative to
   the limb root, scaled by the ratio of limb lengths, and the limb is re-solved with the IKAN solver using the
   scaled source elbow/knee as the swivel reference. The target's own joint limits hold throughout.
The root moves by the source's root displacement scaled by the ratio of leg lengths.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rig import namemaps
from rig.clip import Clip
from rig.fk import world_rotations_translations
from rig.rotation import matrix_to_quat
from rig.skeleton import Skeleton

from .errors import RetargetError
from .ik import Limb

LIMBS = {"l_arm": ("l_shoulder", "l_elbow", "l_radiocarpal"), "r_arm": ("r_shoulder", "r_elbow", "r_radiocarpal"),
         "l_leg": ("l_hip", "l_knee", "l_talocrural"), "r_leg": ("r_hip", "r_knee", "r_talocrural")}


def _bone_dir(skel: Skeleton, j: int) -> np.ndarray | None:
    """Rest direction (world) from joint j to the mean of its children, or None for a leaf."""
    kids = np.flatnonzero(skel.parents == j)
    if not len(kids):
        return None
    d = skel.centers[kids].mean(axis=0) - skel.centers[j]
    n = np.linalg.norm(d)
    return d / n if n > 1e-9 else None


def _align(a: np.ndarray | None, b: np.ndarray | None) -> np.ndarray:
    """Smallest rotation taking unit a onto unit b (identity when either is missing)."""
    if a is None or b is None:
        return np.eye(3)
    v, c = np.cross(a, b), float(np.dot(a, b))
    if c < -1 + 1e-9:  # opposite: turn half way round any axis normal to a
        axis = np.cross(a, [1.0, 0, 0]) if abs(a[0]) < 0.9 else np.cross(a, [0, 1.0, 0])
        axis /= np.linalg.norm(axis)
        return 2 * np.outer(axis, axis) - np.eye(3)
    k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + k + k @ k / (1 + c)


def _chain_length(skel: Skeleton, a: str, b: str) -> float:
    idx = skel.chain(a, b)
    return float(sum(np.linalg.norm(skel.centers[i] - skel.centers[p]) for p, i in zip(idx, idx[1:])))


@dataclass
class Retargeter:
    """Map clips of ``source`` onto ``target``. ``names`` maps source joint names to H-Anim names (default:
    detected); ``ik_limbs`` are the LIMBS keys re-solved in task space."""

    source: Skeleton
    target: Skeleton
    names: dict[str, str] | None = None
    ik_limbs: tuple[str, ...] = ()
    pairs: list[tuple[int, int]] = field(init=False)

    def __post_init__(self):
        names = self.names if self.names is not None else namemaps.detect(self.source.names)[1]
        self.pairs = [(self.source.index(s), self.target.index(h)) for s, h in names.items() if h in self.target]
        if not self.pairs:
            raise RetargetError(f"no joint of {self.source.name!r} matches a joint of {self.target.name!r}; "
                                "give a name map")
        self._s_of_t = {t: s for s, t in self.pairs}
        # rest correction per matched joint: target rest bone direction -> source rest bone direction
        self._corr = {t: _align(_bone_dir(self.target, t), _bone_dir(self.source, s)) for s, t in self.pairs}
        src_root = self._s_of_t.get(0)
        if src_root is None:
            raise RetargetError("the source has no joint that maps onto the target's root")
        self._src_root = src_root
        self._scale = self._ratio(("l_hip", "l_talocrural"), fallback=self.target.height / max(self.source.height,
                                                                                               1e-9))
        self._limbs = {}
        for key in self.ik_limbs:
            if key not in LIMBS:
                raise RetargetError(f"unknown limb {key!r}; choose from {', '.join(LIMBS)}")
            r, m, e = LIMBS[key]
            src = [self._source_index(n) for n in (r, m, e)]
            if None in src:
                raise RetargetError(f"limb {key}: the source has no joints for {r}, {m}, {e}")
            self._limbs[key] = (Limb(self.target, r, m, e), src,
                                _chain_length(self.target, r, e) / max(self._chain_src(src), 1e-9))

    def _source_index(self, hanim_name: str):
        t = self.target.index(hanim_name) if hanim_name in self.target else None
        return self._s_of_t.get(t)

    def _chain_src(self, src) -> float:
        names = self.source.names
        return _chain_length(self.source, names[src[0]], names[src[-1]])

    def _ratio(self, chain, fallback: float) -> float:
        """Target over source length of an H-Anim chain (e.g. hip to ankle), or ``fallback`` if either lacks it."""
        src = [self._source_index(n) for n in chain]
        if None in src:
            return fallback
        length = self._chain_src(src)
        return _chain_length(self.target, *chain) / length if length > 1e-9 else fallback

    def __call__(self, clip: Clip) -> Clip:
        if clip.skeleton is not self.source and clip.skeleton.names != self.source.names:
            raise RetargetError("the clip is not on this retargeter's source skeleton")
        f, tj = clip.frames, len(self.target)
        swr, swt = world_rotations_translations(self.source, clip.rotations, clip.root_position, clip.offsets)
        world = np.broadcast_to(np.eye(3), (f, tj, 3, 3)).copy()
        for j in range(tj):  # world rotations parents-first; unmatched joints follow their parent
            s = self._s_of_t.get(j)
            if s is not None:
                world[:, j] = swr[:, s] @ self._corr[j]
            elif j > 0:
                world[:, j] = world[:, self.target.parents[j]]
        local = world.copy()
        par = self.target.parents
        local[:, 1:] = np.swapaxes(world[:, par[1:]], -1, -2) @ world[:, 1:]
        src0 = self.source.centers[self._src_root]
        root = self.target.centers[0] + (swt[:, self._src_root] - src0) * self._scale
        out = Clip(self.target, matrix_to_quat(local), root, clip.rate)
        if self._limbs:
            self._solve_limbs(out, swt)
        return out

    def _solve_limbs(self, out: Clip, swt: np.ndarray) -> None:
        for limb, src, ratio in self._limbs.values():
            r_t, _, e_t = limb.joints
            wr, wt = world_rotations_translations(self.target, out.rotations, out.root_position)
            parent = self.target.parents[r_t]
            base = np.zeros((out.frames, 4, 4))
            base[:, :3, :3], base[:, :3, 3], base[:, 3, 3] = wr[:, parent], wt[:, parent], 1.0
            target = wt[:, r_t] + (swt[:, src[2]] - swt[:, src[0]]) * ratio
            elbow = wt[:, r_t] + (swt[:, src[1]] - swt[:, src[0]]) * ratio
            q, _ = limb.solve(target, wr[:, e_t], reference=elbow, base=base)  # keep the hand's world turn
            out.rotations[:, limb.joints] = q
