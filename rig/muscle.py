"""The muscle layer (seed 7.5.2): action lines attached to the skeleton that bulge the skin as they shorten.

An action line runs from an origin fixed to one joint to an insertion fixed to another, through control points
placed by linear interpolation between them every frame (7.5.2.2). Each control point k carries a force field
inversely proportional to the length of its action-line segments, ``F_k = c / l_k``; as the joint between the
attachments flexes the line shortens, the fields grow and the skin bound to them bumps out; a lengthening line
relaxes it (Fig 7.13). A skin vertex is anchored to its nearest action line and, on it, to its three nearest
control points with inverse-distance weights (Fig 7.16). The push is along the vertex's outward direction from the
line at rest, ``amplitude * sum_k w_k belly_k (F_k / F0_k - 1)``, where ``belly_k`` tapers the fusiform muscle to
its tendons. Displacements are computed in the rest frame, then skinned with the rest of the vertex.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import RigError
from .skeleton import Skeleton


@dataclass
class ActionLine:
    """origin/insertion: rest world positions (3,) metres, fixed to joints ``origin_joint``/``insertion_joint``
    (names); ``points`` control points including both ends; ``amplitude`` (m) skin push per unit of relative
    force change; ``reach`` (m) how far from the line skin vertices are anchored."""

    name: str
    origin_joint: str
    origin: np.ndarray
    insertion_joint: str
    insertion: np.ndarray
    points: int = 6
    amplitude: float = 0.05
    reach: float = 0.07


def _unit(v):
    return v / np.linalg.norm(v)


def default_lines(skel: Skeleton) -> list[ActionLine]:
    """Biceps, triceps, quadriceps, hamstrings and calf on both sides of an H-Anim LOA >= 1 skeleton
    (an empty list for a skeleton lacking those joints). Positions scale with the skeleton."""
    need = [f"{s}_{n}" for s in "lr" for n in ("hip", "knee", "talocrural", "shoulder", "elbow", "radiocarpal")]
    if any(n not in skel for n in need):
        return []
    c = lambda n: skel.centers[skel.index(n)]  # noqa: E731
    s = np.linalg.norm(c("l_hip") - c("l_talocrural")) / 0.8468
    up = _unit(0.5 * (c("l_shoulder") + c("r_shoulder")) - 0.5 * (c("l_hip") + c("r_hip")))
    lat = _unit(c("l_hip") - c("r_hip"))
    fwd = _unit(np.cross(lat, up))
    lines = []
    for side in "lr":
        sh, el, wr = c(f"{side}_shoulder"), c(f"{side}_elbow"), c(f"{side}_radiocarpal")
        hp, kn, an = c(f"{side}_hip"), c(f"{side}_knee"), c(f"{side}_talocrural")
        lines += [
            ActionLine(f"{side}_biceps", f"{side}_shoulder", sh + 0.12 * (el - sh) + fwd * 0.028 * s,
                       f"{side}_elbow", el + 0.14 * (wr - el) + fwd * 0.022 * s, amplitude=0.06 * s,
                       reach=0.06 * s),
            ActionLine(f"{side}_triceps", f"{side}_shoulder", sh + 0.12 * (el - sh) - fwd * 0.03 * s,
                       f"{side}_elbow", el - fwd * 0.03 * s + 0.03 * (wr - el), amplitude=0.04 * s, reach=0.06 * s),
            ActionLine(f"{side}_quadriceps", f"{side}_hip", hp + 0.1 * (kn - hp) + fwd * 0.06 * s,
                       f"{side}_knee", kn + 0.1 * (an - kn) + fwd * 0.045 * s, amplitude=0.04 * s,
                       reach=0.09 * s),
            ActionLine(f"{side}_hamstrings", f"{side}_hip", hp + 0.1 * (kn - hp) - fwd * 0.07 * s,
                       f"{side}_knee", kn + 0.08 * (an - kn) - fwd * 0.045 * s, amplitude=0.04 * s,
                       reach=0.09 * s),
            ActionLine(f"{side}_gastrocnemius", f"{side}_knee", kn + 0.05 * (an - kn) - fwd * 0.045 * s,
                       f"{side}_talocrural", an - fwd * 0.06 * s + 0.04 * (kn - an), amplitude=0.04 * s,
                       reach=0.07 * s),
        ]
    return lines


class MuscleLayer:
    """Action lines bound to one skin.

    line      (V,) index of each vertex's action line, -1 for vertices no muscle moves
    cps       (V, 3) its three nearest control points; cw (V, 3) their weights (rows sum to 1)
    direction (V, 3) rest outward unit vector from the line; falloff (V,) in [0, 1] with distance from the line
    """

    def __init__(self, skin, lines: list[ActionLine]):
        skel = skin.skeleton
        if skel is None:
            raise RigError("muscles need a skin bound to a skeleton")
        self.lines = list(lines)
        self.skeleton = skel
        n = len(skin.vertices)
        self.line = np.full(n, -1, np.int64)
        self.cps = np.zeros((n, 3), np.int64)
        self.cw = np.zeros((n, 3))
        self.direction = np.zeros((n, 3))
        self.falloff = np.zeros(n)
        if not self.lines:
            return
        self.attach = np.array([[skel.index(a.origin_joint), skel.index(a.insertion_joint)] for a in self.lines])
        self.ends = np.array([[a.origin, a.insertion] for a in self.lines], float)          # (L, 2, 3)
        self.npts = np.array([a.points for a in self.lines])
        if np.any(self.npts < 3):
            raise RigError("an action line needs at least 3 control points (origin, one inner, insertion)")
        self.amp = np.array([a.amplitude for a in self.lines])
        rest = self._points(self.ends[None])[0]                                            # (L, P, 3)
        self.rest_force = self._forces(rest)                                               # (L, P)
        v = skin.vertices
        best = np.full(n, np.inf)
        for li, a in enumerate(self.lines):
            owners = {skel.index(a.origin_joint), skel.index(a.insertion_joint)}
            ok = np.isin(skin.parts, list(owners)) if skin.parts is not None else np.ones(n, bool)
            p0, p1 = self.ends[li]
            ab = p1 - p0
            t = np.clip((v - p0) @ ab / (ab @ ab), 0, 1)
            foot = p0 + t[:, None] * ab
            d = np.linalg.norm(v - foot, axis=1)
            take = ok & (d < a.reach) & (d < best)
            best[take] = d[take]
            self.line[take] = li
            self.direction[take] = (v[take] - foot[take]) / np.maximum(d[take, None], 1e-9)
            self.falloff[take] = (1 - (d[take] / a.reach) ** 2) ** 2
            pts = rest[li, :self.npts[li]]
            dc = np.linalg.norm(v[take, None, :] - pts[None], axis=2)                     # (n, P)
            near = np.argsort(dc, axis=1)[:, :3]
            inv = 1.0 / np.maximum(np.take_along_axis(dc, near, 1), 1e-6)
            self.cps[take] = near
            self.cw[take] = inv / inv.sum(axis=1, keepdims=True)

    # --- geometry per frame --------------------------------------------------------------------------------
    def _points(self, ends) -> np.ndarray:
        """Control points (F, L, P, 3) by linear interpolation between the ends (F, L, 2, 3); P = max points,
        lines with fewer repeat their insertion."""
        p = int(self.npts.max())
        u = np.minimum(np.arange(p)[None, :] / (self.npts[:, None] - 1), 1.0)             # (L, P)
        return ends[:, :, :1] + u[None, :, :, None] * (ends[:, :, 1:] - ends[:, :, :1])

    def _forces(self, pts) -> np.ndarray:
        """Force field (..., L, P) at each control point: inverse of the mean length of its segments."""
        seg = np.linalg.norm(np.diff(pts, axis=-2), axis=-1)                               # (..., L, P-1)
        seg = np.maximum(seg, 1e-9)
        left = np.concatenate([seg[..., :1], seg], axis=-1)
        right = np.concatenate([seg, seg[..., -1:]], axis=-1)
        return 2.0 / (left + right)

    def control_points(self, matrices) -> np.ndarray:
        """Posed control points (F, L, P, 3) from the skin's skinning matrices (F, J, 4, 4): each end moves
        rigidly with the joint it is fixed to."""
        m = np.asarray(matrices, float)
        ends = np.empty((m.shape[0], len(self.lines), 2, 3))
        for k in range(2):
            jt = self.attach[:, k]
            mj = m[:, jt]
            ends[:, :, k] = np.einsum("flab,lb->fla", mj[..., :3, :3], self.ends[:, k]) + mj[..., :3, 3]
        return self._points(ends)

    def activation(self, matrices) -> np.ndarray:
        """Relative force change per control point (F, L, P): > 0 where the line shortened (bulge)."""
        gain = self._forces(self.control_points(matrices)) / self.rest_force[None] - 1.0
        p = gain.shape[-1]
        belly = np.sin(np.pi * np.minimum(np.arange(p)[None, :] / (self.npts[:, None] - 1), 1.0))
        return np.maximum(gain, -0.5) * belly[None]

    def displacement(self, matrices) -> np.ndarray:
        """Rest-frame vertex displacements (F, V, 3), metres, for skinning matrices (F, J, 4, 4)."""
        m = np.asarray(matrices, float)
        out = np.zeros((m.shape[0],) + self.direction.shape)
        if not self.lines:
            return out
        act = self.activation(m)                                                      # (F, L, P)
        idx = np.flatnonzero(self.line >= 0)
        li = self.line[idx]
        g = np.sum(act[:, li[:, None], self.cps[idx]] * self.cw[idx][None], axis=-1)       # (F, n)
        out[:, idx] = (g * self.amp[li] * self.falloff[idx])[..., None] * self.direction[idx][None]
        return out


def attach_muscles(skin, lines: list[ActionLine] | None = None) -> MuscleLayer:
    """Bind action lines (default: :func:`default_lines` of the skin's skeleton) to ``skin``; sets skin.muscles."""
    layer = MuscleLayer(skin, default_lines(skin.skeleton) if lines is None else lines)
    skin.muscles = layer
    return layer
