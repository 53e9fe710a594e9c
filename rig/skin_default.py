"""A default skin for any H-Anim skeleton: a "blobby man" (seed 7.1.3) polygonised by marching cubes.

The body is a soft union of tapered capsules laid along the bones. Each capsule i has a field
``f_i(p) = exp(k (1 - (d / r(t))^2))`` (Blinn's exponentially decreasing field, d the distance to the capsule's
axis segment, r(t) its radius there), so a lone capsule's surface is exactly at d = r; the skin is the level set
``sum f_i = 1``. Where capsules meet at a joint the fields add and blend the limbs smoothly.

Each capsule belongs to one joint (the thigh to the hip, the forearm to the elbow: seed 7.5.3.2, step 1), and every
vertex belongs to the capsule whose field dominates there; that is the vertex's body part, which
:func:`rig.binding.bind` starts from. Proportions follow the skeleton (radii scale with its size), so a T-posed BVH
skeleton gets a T-posed body. Skeletons without the H-Anim limb joints get one capsule per bone.
"""
from __future__ import annotations

import numpy as np
from skimage.measure import marching_cubes

from .errors import RigError
from .skeleton import Skeleton
from .skin import Skin
from .skinning import vertex_normals

#: Blinn's blobbiness: larger is a harder union (less swelling where capsules overlap)
BLOBBINESS = 5.0
_STD_SPAN = 0.8468 + 0.5252  # hip->ankle plus hip-centre->shoulder-centre of the standard humanoid, metres
_SPINE = ("humanoid_root", "sacroiliac")


class Capsule:
    """A tapered capsule along a polyline: points (N, 3) with radii (N,), metres, owned by joint ``owner``
    (-1: each vertex goes to the spine bone nearest to it, for the trunk). A polyline rather than a chain of
    capsules keeps the surface smooth where its segments meet (chained fields would add and bulge there)."""

    def __init__(self, points, radii, owner: int):
        self.points = np.asarray(points, float).reshape(-1, 3)
        self.radii = np.asarray(radii, float).reshape(-1)
        self.owner = int(owner)

    def field(self, p: np.ndarray) -> np.ndarray:
        """Field value at points (..., 3): the strongest of the polyline's segments."""
        best = None
        pts, rad = self.points, self.radii
        for a, b, ra, rb in zip(pts[:-1], pts[1:], rad[:-1], rad[1:]) if len(pts) > 1 else [(pts[0], pts[0],
                                                                                                rad[0], rad[0])]:
            ab = b - a
            ll = float(ab @ ab)
            t = np.zeros(p.shape[:-1]) if ll < 1e-18 else np.clip(((p - a) @ ab) / ll, 0.0, 1.0)
            d2 = np.sum((p - (a + t[..., None] * ab)) ** 2, axis=-1)
            r = ra + (rb - ra) * t
            x = d2 / (r * r)
            best = x if best is None else np.minimum(best, x)
        return np.exp(BLOBBINESS * (1.0 - best))

    def bounds(self, reach: float = 2.2):
        r = self.radii.max() * reach
        return self.points.min(axis=0) - r, self.points.max(axis=0) + r


def _get(skel: Skeleton, name: str):
    return skel.centers[skel.index(name)] if name in skel else None


def _site(skel: Skeleton, name: str, joint: str | None = None):
    """A site's rest position by name, else (BVH End Sites) the first site on ``joint``, else None."""
    for s in skel.sites:
        if s.name == name:
            return skel.centers[s.joint] + s.offset
    if joint is not None and joint in skel:
        j = skel.index(joint)
        for s in skel.sites:
            if s.joint == j:
                return skel.centers[j] + s.offset
    return None


def _unit(v):
    n = np.linalg.norm(v)
    return v / n if n > 1e-12 else v


def _is_spine(name: str) -> bool:
    return name in _SPINE or (name[:2] in ("vl", "vt", "vc") and name[2:].isdigit())


_LIMB = ("hip", "knee", "talocrural", "shoulder", "elbow", "radiocarpal")


def anatomical_capsules(skel: Skeleton) -> list[Capsule] | None:
    """Capsules shaped like a human body around an H-Anim skeleton with LOA 1 limb joints, or None."""
    need = ["skullbase"] + [f"{s}_{n}" for s in "lr" for n in _LIMB]
    if any(n not in skel for n in need):
        return None
    c = {n: _get(skel, n) for n in need}
    hip_mid = 0.5 * (c["l_hip"] + c["r_hip"])
    sh_mid = 0.5 * (c["l_shoulder"] + c["r_shoulder"])
    span = (np.linalg.norm(c["l_hip"] - c["l_talocrural"]) + np.linalg.norm(sh_mid - hip_mid))
    s = span / _STD_SPAN
    up = _unit(sh_mid - hip_mid)
    lat = _unit(c["l_hip"] - c["r_hip"])
    lat = _unit(lat - (lat @ up) * up)
    fwd = np.cross(lat, up)
    floor = min([float(skel.centers[:, 1].min())] + [float(p[1]) for p in (_site(skel, "l_heel"),
                                                                           _site(skel, "l_toe_tip")) if p is not None])
    idx = skel.index
    caps: list[Capsule] = []

    def add(p0, p1, r0, r1, owner):
        caps.append(Capsule([p0, p1], [r0 * s, r1 * s], owner))

    def chain(points, radii, owner):
        caps.append(Capsule(points, np.asarray(radii) * s, owner))

    for side in "lr":
        sgn = 1.0 if side == "l" else -1.0
        hip, knee, ankle = c[f"{side}_hip"], c[f"{side}_knee"], c[f"{side}_talocrural"]
        sho, elb, wri = c[f"{side}_shoulder"], c[f"{side}_elbow"], c[f"{side}_radiocarpal"]
        # legs: thigh, calf with its belly, foot and toes on the floor
        add(hip - lat * sgn * 0.015 * s, knee, 0.076, 0.052, idx(f"{side}_hip"))
        belly = knee + 0.3 * (ankle - knee) - fwd * 0.015 * s
        add(knee, belly, 0.050, 0.056, idx(f"{side}_knee"))
        add(belly, ankle, 0.056, 0.032, idx(f"{side}_knee"))
        mtp = _get(skel, f"{side}_metatarsophalangeal")
        toe = _site(skel, f"{side}_toe_tip", f"{side}_metatarsophalangeal")
        heel = _site(skel, f"{side}_heel")
        foot_dir = _unit(((mtp if mtp is not None else ankle + fwd * 0.11 * s) - ankle) * np.array([1, 0, 1]))
        if np.linalg.norm(foot_dir) < 0.5:
            foot_dir = fwd
        rs = 0.028 * s
        heel_p = (heel if heel is not None else ankle - foot_dir * 0.04 * s) * np.array([1, 0, 1])
        mtp_p = (mtp if mtp is not None else ankle + foot_dir * 0.11 * s) * np.array([1, 0, 1])
        toe_p = (toe if toe is not None else mtp_p + foot_dir * 0.1 * s) * np.array([1, 0, 1])
        for p in (heel_p, mtp_p, toe_p):
            p[1] = floor + rs + 0.008 * s  # the soft union swells the sole ~8 mm below its capsules
        ankle_owner = idx(f"{side}_talocrural")
        add(ankle, heel_p + foot_dir * 0.02 * s, 0.034, 0.030, ankle_owner)
        add(heel_p, mtp_p, 0.030, 0.030, ankle_owner)
        toe_owner = idx(f"{side}_metatarsophalangeal") if mtp is not None else ankle_owner
        add(mtp_p, toe_p - foot_dir * 0.01 * s, 0.026, 0.018, toe_owner)
        # arms: deltoid, upper arm, forearm, a flat hand
        arm = _unit(elb - sho)
        add(sho - arm * 0.01 * s, sho + arm * 0.07 * s, 0.048, 0.045, idx(f"{side}_shoulder"))
        add(sho, elb, 0.046, 0.036, idx(f"{side}_shoulder"))
        # forearm and hand sit a little outward of their bones (the carrying angle), clear of hip and thigh
        fore = _unit(wri - elb)
        out = lat * sgn - (lat * sgn @ fore) * fore
        out = out / np.linalg.norm(out) * 0.008 * s if np.linalg.norm(out) > 0.3 else np.zeros(3)
        tip = _site(skel, f"{side}_hand_tip", f"{side}_radiocarpal")
        tip = wri + fore * 0.17 * s if tip is None else tip
        add(elb, wri + out, 0.036, 0.025, idx(f"{side}_elbow"))
        width = _unit(fwd - (fwd @ fore) * fore)
        for o in (-1, 1):
            add(wri + out + width * o * 0.018 * s, tip + out - fore * 0.02 * s + width * o * 0.014 * s, 0.020,
                0.013, idx(f"{side}_radiocarpal"))
        # shoulder girdle: the clavicle's own joint where the skeleton has one, otherwise the chest
        girdle = sh_mid - up * 0.03 * s
        owner = idx(f"{side}_sternoclavicular") if f"{side}_sternoclavicular" in skel else -1
        add(girdle + lat * sgn * 0.04 * s, sho - up * 0.012 * s, 0.052, 0.045, owner)
    # trunk: two columns from the hips to the shoulders, each vertex to its nearest spine bone
    for sgn in (1.0, -1.0):
        # narrow enough that the hanging arms and hands stay apart from the trunk (no webbing when raised)
        col = [hip_mid + lat * sgn * 0.055 * s - up * 0.03 * s - fwd * 0.01 * s,
               hip_mid + lat * sgn * 0.045 * s + up * 0.20 * s,
               hip_mid + lat * sgn * 0.05 * s + up * 0.38 * s + fwd * 0.005 * s,
               sh_mid + lat * sgn * 0.06 * s - up * 0.05 * s - fwd * 0.01 * s]
        chain(col, [0.095, 0.088, 0.095, 0.078], -1)
    skull = c["skullbase"]
    add(sh_mid - up * 0.04 * s, skull + up * 0.02 * s, 0.058, 0.050, -1)
    top = _site(skel, "skull_vertex", "skullbase")
    top = skull + up * 0.13 * s if top is None else top
    head = idx("skullbase")
    cranium = top - up * 0.088 * s + fwd * 0.01 * s
    add(cranium - up * 0.012 * s, cranium + up * 0.004 * s, 0.084, 0.084, head)
    add(skull - up * 0.035 * s + fwd * 0.075 * s, skull + up * 0.045 * s + fwd * 0.07 * s, 0.042, 0.052, head)
    return caps


def bone_capsules(skel: Skeleton) -> list[Capsule]:
    """One capsule per bone (joint -> child), radius a fraction of its length: any skeleton at all."""
    s = max(skel.height, 1e-6) / 1.75
    caps = []
    for c in range(1, len(skel)):
        p = skel.parents[c]
        a, b = skel.centers[p], skel.centers[c]
        r = float(np.clip(0.14 * np.linalg.norm(b - a), 0.015 * s, 0.09 * s))
        caps.append(Capsule([a, b], [r, 0.8 * r], p))
    for site in skel.sites:
        a = skel.centers[site.joint]
        r = float(np.clip(0.2 * np.linalg.norm(site.offset), 0.015 * s, 0.08 * s))
        caps.append(Capsule([a, a + site.offset], [r, 0.8 * r], site.joint))
    if not caps:
        caps.append(Capsule([skel.centers[0]], [0.1 * s], 0))
    return caps


def polygonise(capsules: list[Capsule], spacing: float):
    """Marching cubes of the soft union at grid ``spacing`` (m). Returns vertices (V, 3), faces (T, 3) wound
    counter-clockwise seen from outside, each vertex's owner joint (V,) (of its dominant capsule; -1 for the
    trunk) and outward unit normals (V, 3) from the field's gradient."""
    lo = np.min([c.bounds()[0] for c in capsules], axis=0) - 2 * spacing
    hi = np.max([c.bounds()[1] for c in capsules], axis=0) + 2 * spacing
    n = np.ceil((hi - lo) / spacing).astype(int) + 1
    if np.prod(n) > 60_000_000:
        raise RigError(f"default skin grid of {n.tolist()} cells is too fine for this skeleton's size")
    vol = np.zeros(tuple(n), np.float32)
    axes = [lo[k] + spacing * np.arange(n[k]) for k in range(3)]
    for cap in capsules:  # each capsule only fills the box its field reaches
        a, b = cap.bounds()
        i0 = np.clip(np.floor((a - lo) / spacing).astype(int), 0, n - 1)
        i1 = np.clip(np.ceil((b - lo) / spacing).astype(int) + 1, 0, n)
        g = np.stack(np.meshgrid(axes[0][i0[0]:i1[0]], axes[1][i0[1]:i1[1]], axes[2][i0[2]:i1[2]],
                                 indexing="ij"), axis=-1)
        vol[i0[0]:i1[0], i0[1]:i1[1], i0[2]:i1[2]] += cap.field(g).astype(np.float32)
    # polygonise the log of the field: near the surface it grows almost linearly with depth, so marching cubes'
    # linear interpolation along cell edges places vertices (and gradient normals) without grid-sized ripples
    vol = np.log(np.maximum(vol, np.float32(1e-30)))
    verts, faces, normals, _ = marching_cubes(vol, level=0.0, spacing=(spacing,) * 3, allow_degenerate=False)
    verts = verts.astype(float) + lo
    faces = faces.astype(np.int64)
    # orient outward: the enclosed volume must come out positive
    v0, v1, v2 = verts[faces[:, 0]], verts[faces[:, 1]], verts[faces[:, 2]]
    if np.sum(np.einsum("ij,ij->i", v0, np.cross(v1, v2))) < 0:
        faces = faces[:, ::-1].copy()
    # the field's gradient gives smooth normals; face normals of a marching-cubes mesh shade in scales
    normals = normals.astype(float)
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    if np.sum(normals * vertex_normals(verts, faces)) < 0:
        normals = -normals
    fields = np.stack([c.field(verts) for c in capsules], axis=1)
    owner = np.array([c.owner for c in capsules])[np.argmax(fields, axis=1)]
    return verts, faces, owner, normals


def _trunk_parts(skel: Skeleton, verts, parts):
    """Give trunk vertices (part -1) the spine joint whose bones pass nearest each of them."""
    trunk = np.flatnonzero(parts < 0)
    if len(trunk) == 0:
        return parts
    best = np.full(len(trunk), np.inf)
    for j, name in enumerate(skel.names):
        if not _is_spine(name):
            continue
        for c in np.flatnonzero(skel.parents == j):
            a, b = skel.centers[j], skel.centers[c]
            ab = b - a
            t = np.clip((verts[trunk] - a) @ ab / max(ab @ ab, 1e-12), 0, 1)
            d = np.linalg.norm(verts[trunk] - (a + t[:, None] * ab), axis=1)
            take = d < best
            best[take] = d[take]
            parts[trunk[take]] = j
    parts[trunk[np.isinf(best)]] = 0
    return parts


def default_skin(skeleton: Skeleton, vertices: int = 17_000, bind: bool = True) -> Skin:
    """The blobby-man skin of ``skeleton`` with about ``vertices`` vertices (the grid is refined until the count
    is within 15 % of it), bound to the skeleton by :func:`rig.binding.bind` unless ``bind`` is False."""
    caps = anatomical_capsules(skeleton) or bone_capsules(skeleton)
    size = max(skeleton.height, max(c.radii.max() for c in caps) * 4)
    spacing = 0.0107 * size / 1.75 * np.sqrt(17_000 / max(vertices, 100))
    for _ in range(4):
        verts, faces, parts, normals = polygonise(caps, spacing)
        ratio = len(verts) / vertices
        if 0.85 < ratio < 1.15:
            break
        spacing *= np.sqrt(ratio)
    parts = _trunk_parts(skeleton, verts, parts)
    skin = Skin(verts, faces, np.zeros((len(verts), 4), np.int64), np.zeros((len(verts), 4)), skeleton=skeleton,
                parts=parts, name=f"default:{skeleton.name}", normals=normals)
    if bind:
        from .binding import bind as _bind
        skin.meta["binding"] = _bind(skin)
    return skin
