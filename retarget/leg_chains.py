"""The two legs' forward kinematics from actuator angles, cheaply enough for every tick of a 100 Hz loop: each foot's
orientation and its sole's lowest point in the frame of the hips' shared parent (the pelvis).

A whole-skeleton FK (:func:`rig.fk.world_rotations_translations` after :func:`robot.actuation.
actuator_to_joint_rotations`) costs ~2 ms a pose; a stabiliser that looks at the feet twice a tick needs only the
six joints of the legs: each joint's rotation is the product of its actuators' axis rotations in their listed order
(as the profile composes them), chained hip -> knee -> ankle -> toe joint along the skeleton's rest offsets."""
from __future__ import annotations

import numpy as np

from robot.profile import Profile

#: H-Anim joints of each leg, hip to toes, and its sole's sites
LEGS = (("l_hip", "l_knee", "l_talocrural", "l_metatarsophalangeal"),
        ("r_hip", "r_knee", "r_talocrural", "r_metatarsophalangeal"))
SOLES = (("l_heel", "l_toe_tip"), ("r_heel", "r_toe_tip"))


class LegChains:
    """Feet of ``profile``'s skeleton for actuator angles (A,): :meth:`feet`. Raises ValueError where the skeleton
    lacks a leg joint or sole site, or the hips do not share a parent."""

    def __init__(self, profile: Profile):
        sk = profile.skeleton
        sites = {s.name: s for s in sk.sites}
        self.joints, self.offsets, self.sites = [], [], []
        parents = set()
        for joints, soles in zip(LEGS, SOLES):
            missing = [j for j in joints if j not in sk] + [s for s in soles if s not in sites]
            if missing:
                raise ValueError(f"{profile.name}: no {', '.join(missing)} in its skeleton")
            idx = [sk.index(j) for j in joints]
            parents.add(int(sk.parents[idx[0]]))
            # per joint: (actuator index, axis, sign) in listed order
            self.joints.append([[(k, a.axis_index, a.axis_sign) for k, a in enumerate(profile.actuators)
                                 if a.joint == j] for j in joints])
            self.offsets.append([np.asarray(sk.offsets[i], float) for i in idx])
            self.sites.append([(idx.index(sites[s].joint), np.asarray(sites[s].offset, float)) for s in soles])
        if len(parents) != 1:
            raise ValueError(f"{profile.name}: the hips do not share a parent joint")
        flat = [a for leg in self.joints for acts in leg for a in acts]      # in the order feet() chains them
        self._acts = tuple(np.array([a[i] for a in flat], dtype=int if i < 2 else float) for i in range(3))

    def feet(self, angles) -> tuple[np.ndarray, np.ndarray]:
        """(foot rotations (2, 3, 3), the lowest of each sole's heel and toe's heights (2,), m), left then right,
        in the hips' parent's frame (H-Anim: +Y up)."""
        angles = np.asarray(angles, float)
        k, axis, sign = self._acts
        turns = _axis_matrices(axis, sign * angles[k])      # every leg actuator's rotation, in one go
        rots, low = np.empty((2, 3, 3)), np.empty(2)
        n = 0
        for leg in range(2):
            r, p = np.eye(3), np.zeros(3)
            frames = []
            for acts, off in zip(self.joints[leg], self.offsets[leg]):
                p = p + r @ off
                for _ in acts:
                    r = r @ turns[n]
                    n += 1
                frames.append((r, p))
            rots[leg] = frames[2][0]
            low[leg] = min(float((frames[j][1] + frames[j][0] @ o)[1]) for j, o in self.sites[leg])
        return rots, low


def _axis_matrices(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotations about coordinate axes ``axis`` (N,) by ``angle`` (N,) (rig.rotation.axis_matrix's)."""
    c, s = np.cos(angle), np.sin(angle)
    m = np.zeros((len(axis), 3, 3))
    rows = np.arange(len(axis))
    i, j = _OTHER[axis, 0], _OTHER[axis, 1]
    m[rows, axis, axis] = 1.0
    m[rows, i, i] = c
    m[rows, j, j] = c
    m[rows, i, j] = -s
    m[rows, j, i] = s
    return m


_OTHER = np.array([(1, 2), (2, 0), (0, 1)])


def roll(rot: np.ndarray, ref: np.ndarray) -> float:
    """rad the foot at ``rot`` is rolled seen from the foot at ``ref`` (3, 3 each): > 0 its left side up (H-Anim:
    +X left)."""
    return float(np.arcsin(np.clip((ref.T @ rot)[1, 0], -1.0, 1.0)))


__all__ = ["LegChains", "roll"]
