"""Joint rotations <-> actuator angles, by a profile's axis order.

A profile lists, per joint, the single-axis servos that drive it, in rotation order: a hip driven by yaw, roll and
pitch servos (axes y, z, x) turns as R = R_y(q_yaw) R_z(q_roll) R_x(q_pitch). So three servos on a joint are the
joint rotation's intrinsic Euler angles in that order; two are the first two of the order completed by the missing
axis (the third, which no servo can make, is dropped); one is the twist about its axis (swing-twist split).
A ``-x``-style axis turns the other way. Batch-first: (F, J, 4) quaternions <-> (F, A) angles in radians.
"""
from __future__ import annotations

import numpy as np

from rig.clip import Clip
from rig.rotation import (axis_quat, matrix_to_euler, quat_identity, quat_mul, quat_normalize, quat_to_matrix,
                          wrap_angle)

from .profile import Profile

_NAMES = "XYZ"


def _groups(profile: Profile):
    """[(joint index, [actuator indices in rotation order])] for every driven joint."""
    skel = profile.skeleton
    out: dict[int, list[int]] = {}
    for k, a in enumerate(profile.actuators):
        out.setdefault(skel.index(a.joint), []).append(k)
    return list(out.items())


def joint_to_actuator_angles(profile: Profile, rotations) -> np.ndarray:
    """Local joint rotations (F, J, 4) of the profile's skeleton -> actuator angles (F, A), rad, in profile order."""
    q = np.asarray(rotations, float)
    f = q.shape[0]
    out = np.zeros((f, len(profile.actuators)))
    for j, acts in _groups(profile):
        axes = [profile.actuators[k].axis_index for k in acts]
        signs = np.array([profile.actuators[k].axis_sign for k in acts])
        if len(set(axes)) != len(axes):
            raise ValueError(f"joint {profile.skeleton.names[j]} has two actuators on the same axis")
        qj = q[:, j]
        if len(acts) == 1:
            ax = axes[0]
            out[:, acts[0]] = signs[0] * 2.0 * np.arctan2(qj[:, 1 + ax], qj[:, 0])
            out[:, acts[0]] = wrap_angle(out[:, acts[0]])
            continue
        order = axes + [a for a in range(3) if a not in axes]
        e = matrix_to_euler(quat_to_matrix(qj), "".join(_NAMES[a] for a in order[:3]))
        out[:, acts] = e[:, : len(acts)] * signs
    return out


def actuator_to_joint_rotations(profile: Profile, angles) -> np.ndarray:
    """Actuator angles (F, A), rad -> local joint rotations (F, J, 4); joints without actuators stay at rest."""
    angles = np.atleast_2d(np.asarray(angles, float))
    f = angles.shape[0]
    q = quat_identity(f, len(profile.skeleton))
    for j, acts in _groups(profile):
        r = quat_identity(f)
        for k in acts:
            a = profile.actuators[k]
            r = quat_mul(r, axis_quat(a.axis_index, a.axis_sign * angles[:, k]))
        q[:, j] = r
    return quat_normalize(q)


def actuator_clip(profile: Profile, angles, rate: float, root_position=None) -> Clip:
    """A clip of the profile's skeleton posed by actuator angles (F, A): how a puppet's encoders become motion."""
    q = actuator_to_joint_rotations(profile, angles)
    if root_position is None:
        root_position = np.broadcast_to(profile.skeleton.centers[0], (q.shape[0], 3))
    return Clip(profile.skeleton, q, root_position, rate)
