"""Rest-pose mapping by bone direction: per matched joint, the rotation that turns the target's rest frame into
the source's, so that ``world_target = world_source @ C`` points every target bone where the source bone points.

A joint's bones are the vectors to its nearest *matched* descendants (twist bones and unmatched joints in between
are looked through), paired one to one with the source's. One bone gives the smallest rotation between the two
directions; several (a root with legs below and a spine above, a chest with neck and arms) give the rotation
that best fits all of them (Kabsch), so a Mixamo Hips whose children point down and up keeps the body upright
rather than following the mean of its children.

Hinges in the middle of a limb (knee, elbow) are mapped from the limb's straight reference instead: a source limb
held straight becomes a target limb at the straightest bend its hinge limit allows. A robot whose rest skeleton
has the knee 18 degrees bent and whose knee servo stops there gets its rest knee for a straight human knee, not a
request 18 degrees past its stop; an H-Anim body that can straighten gets a straight knee.
"""
from __future__ import annotations

import numpy as np

from rig.rotation import matrix_to_quat, quat_slerp, quat_to_matrix
from rig.skeleton import Skeleton

#: limb hinges and the joints either side of them (H-Anim names)
HINGES = {"l_knee": ("l_hip", "l_talocrural"), "r_knee": ("r_hip", "r_talocrural"),
          "l_elbow": ("l_shoulder", "l_radiocarpal"), "r_elbow": ("r_shoulder", "r_radiocarpal")}


def align(a, b) -> np.ndarray:
    """Smallest rotation (3, 3) taking direction a onto direction b (identity when either is missing or zero)."""
    if a is None or b is None:
        return np.eye(3)
    a, b = np.asarray(a, float), np.asarray(b, float)
    na, nb = np.linalg.norm(a), np.linalg.norm(b)
    if na < 1e-12 or nb < 1e-12:
        return np.eye(3)
    a, b = a / na, b / nb
    v, c = np.cross(a, b), float(np.dot(a, b))
    if c < -1 + 1e-9:  # opposite: turn half way round any axis normal to a
        axis = np.cross(a, [1.0, 0, 0]) if abs(a[0]) < 0.9 else np.cross(a, [0, 1.0, 0])
        axis /= np.linalg.norm(axis)
        return 2 * np.outer(axis, axis) - np.eye(3)
    k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + k + k @ k / (1 + c)


def fit_rotation(a, b) -> np.ndarray:
    """Rotation R (3, 3) with R @ a_i closest to b_i over unit directions a, b (N, 3) (Kabsch). Directions that
    all lie on one line fix no turn about it: the smallest rotation between their means is used then."""
    a = a / np.linalg.norm(a, axis=1, keepdims=True)
    b = b / np.linalg.norm(b, axis=1, keepdims=True)
    if len(a) == 1 or np.linalg.matrix_rank(a, tol=1e-6) < 2 or np.linalg.matrix_rank(b, tol=1e-6) < 2:
        return align(a.mean(axis=0), b.mean(axis=0))
    u, _, vt = np.linalg.svd(b.T @ a)
    d = np.sign(np.linalg.det(u @ vt))
    return u @ np.diag([1.0, 1.0, d]) @ vt


def matched_bones(target: Skeleton, source: Skeleton, s_of_t: dict[int, int], j: int):
    """(target vectors, source vectors) (N, 3) from joint j to its nearest matched descendants, paired."""
    kids, frontier = [], list(np.flatnonzero(target.parents == j))
    while frontier:
        k = int(frontier.pop())
        if k in s_of_t:
            kids.append(k)
        else:
            frontier.extend(np.flatnonzero(target.parents == k))
    s = s_of_t[j]
    kids = [k for k in kids if _is_below(source, s_of_t[k], s)]
    vt = target.centers[kids] - target.centers[j]
    vs = source.centers[[s_of_t[k] for k in kids]] - source.centers[s]
    keep = (np.linalg.norm(vt, axis=1) > 1e-9) & (np.linalg.norm(vs, axis=1) > 1e-9)
    return vt[keep], vs[keep]


def _is_below(skel: Skeleton, k: int, j: int) -> bool:
    while k > j:
        k = int(skel.parents[k])
    return k == j


def _straightening(skel: Skeleton, hip: int, knee: int, ankle: int) -> np.ndarray:
    """Smallest rotation (3, 3) that lines the lower bone (knee -> ankle) up with the upper (hip -> knee)."""
    c = skel.centers
    return align(c[ankle] - c[knee], c[knee] - c[hip])


def reference_bend(target: Skeleton, hinge_lower: float, hinge_upper: float, idx) -> np.ndarray:
    """The target hinge's straight reference (3, 3): its straightening rotation, cut short where the hinge limit
    (about local x, rad) stops it."""
    full = _straightening(target, *idx)
    q = matrix_to_quat(full)
    angle = 2 * np.arctan2(np.linalg.norm(q[1:]), q[0])
    about_x = 2 * np.arctan2(q[1], q[0])  # the part of the straightening the hinge axis carries
    if angle < 1e-9 or abs(about_x) < 1e-9:
        return full
    allowed = max(about_x, min(hinge_lower, 0.0)) if about_x < 0 else min(about_x, max(hinge_upper, 0.0))
    frac = float(np.clip(allowed / about_x, 0.0, 1.0))
    return quat_to_matrix(quat_slerp(np.array([1.0, 0, 0, 0]), q, frac))


def hinge_limits(profile) -> dict[int, tuple[float, float]]:
    """{joint index: (lower, upper) rad about local x} for every joint a robot profile's actuators drive; an axis
    no actuator turns is pinned at [0, 0]."""
    from .ik.servo_limb import _completed  # the one reading of actuator signs and pinned axes

    skel = profile.skeleton
    out = {}
    for j in sorted({skel.index(a.joint) for a in profile.actuators}):
        acts = profile.joint_actuators(skel.names[j])
        _, lo, hi, _ = _completed(acts, [a.axis_index for a in acts])
        out[j] = (float(lo[0]), float(hi[0]))
    return out


def corrections(source: Skeleton, target: Skeleton, s_of_t: dict[int, int], hinge_limits=None) -> dict[int, np.ndarray]:
    """{target joint: C (3, 3)} for every matched target joint. ``hinge_limits`` maps a target hinge index to its
    (lower, upper) limit about local x, rad (default: the target skeleton's)."""
    out = {}
    for j in s_of_t:  # parents first: the hinge rule needs its parent's correction
        vt, vs = matched_bones(target, source, s_of_t, j)
        out[j] = fit_rotation(vt, vs) if len(vt) else np.eye(3)
    for name, (up, down) in HINGES.items():
        if not all(n in target for n in (up, name, down)):
            continue
        t = [target.index(n) for n in (up, name, down)]
        if not all(k in s_of_t for k in t):
            continue
        s = [s_of_t[k] for k in t]
        lo, hi = (hinge_limits or {}).get(t[1], (target.lower[t[1], 0], target.upper[t[1], 0]))
        # source straight (relative turn P_s) -> target at its reference R: C_hinge = P_s^T C_parent R
        out[t[1]] = _straightening(source, *s).T @ out[t[0]] @ reference_bend(target, lo, hi, t)
    return out
