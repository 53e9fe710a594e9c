"""Servo limbs: an SRS chain whose joints carry only the axes a robot profile gives them, solved in closed form.

A profile lists the actuators of each joint in rotation order (rig.profile: hip yaw, roll, pitch = y, z, x), each
with an axis (x, y, z, or negated) and angle limits. A joint with three actuators is a full spherical joint in that
Euler order. A joint with two is a spherical joint whose third angle is pinned to zero, written here as the
completed order (the two listed axes, then the missing one) with limits [0, 0] on the missing angle. That pin is
one equation in the swivel angle, ``m_ij(psi) = 0`` for the matrix entry that carries the missing angle, and since
every entry is affine in (cos psi, sin psi) it has at most two roots: the special cases are solved exactly, with no
search. This covers:

- a 6-DOF leg (hip yaw/roll/pitch, knee, ankle pitch/roll) for a foot position and orientation: the ankle's pin
  fixes the swivel;
- a 3-DOF arm (shoulder pitch/roll, elbow) or 4-DOF arm (shoulder 2 + elbow + one wrist axis) for a hand position:
  the shoulder's pin fixes the swivel;
- a 4- or 5-DOF arm with a 3-axis shoulder for a hand position: the swivel is free (or requested) as in
  :class:`~.limb.Limb`.

Of the (up to two) roots the one within every limit is taken, the one nearest the requested swivel (0 by default)
when both are; with none within limits the least-violating one is clipped into the limits and flagged. Requests the
axes cannot express (an orientation for a wrist with fewer than two axes) are refused.
"""
from __future__ import annotations

import numpy as np

from robot.profile import AXES, Profile
from rig.rotation import axis_matrix, matrix_to_quat, quat_to_matrix

from ..errors import RetargetError
from .limb import Limb

_LETTERS = "XYZ"


def _joint_axes(profile: Profile, joint: str, allowed: range):
    acts = profile.joint_actuators(joint)
    if len(acts) not in allowed:
        raise RetargetError(f"profile {profile.name!r}: joint {joint} has {len(acts)} actuators, a servo limb needs "
                            f"{allowed.start} to {allowed.stop - 1} there")
    axes = [AXES[a.axis][0] for a in acts]
    if len(set(axes)) != len(axes):
        raise RetargetError(f"profile {profile.name!r}: joint {joint} has two actuators about the same axis")
    return acts, axes


def _completed(acts, axes):
    """(order string, lower xyz, upper xyz, missing count): listed axes first, missing ones pinned at zero."""
    order = axes + [k for k in range(3) if k not in axes]
    lo, hi = np.zeros(3), np.zeros(3)
    for a, k in zip(acts, axes):
        # an actuator turning about -axis by t rotates about +axis by -t
        lo[k], hi[k] = (a.lower, a.upper) if a.axis_sign > 0 else (-a.upper, -a.lower)
    return "".join(_LETTERS[k] for k in order), lo, hi, 3 - len(axes)


class ServoLimb(Limb):
    """A reduced-DOF limb on a robot profile's actuators.

    profile              a loaded rig.profile.Profile (its skeleton gives the limb lengths)
    root, middle, end    H-Anim joint names; the middle joint needs one actuator about +-x (the hinge), the root two
                         or three, the end none to three
    projection, side, workers, backend   as for :class:`~.limb.Limb`

    ``solve`` takes the same arguments and returns the same ``(q, info)`` as :meth:`Limb.solve`; ``info.actuators``
    (N, A) holds the servo angles in the order of :attr:`actuator_names` (root's, middle's, end's actuators each
    in profile order), already within every actuator's limits.
    """

    def __init__(self, profile: Profile, root: str, middle: str, end: str, *, projection=None,
                 side: float | None = None, workers: int | None = None, backend: str | None = None):
        self.profile = profile
        ra, rx = _joint_axes(profile, root, range(2, 4))
        ma, mx = _joint_axes(profile, middle, range(1, 2))
        ea, ex = _joint_axes(profile, end, range(0, 4))
        if mx[0] != 0:
            raise RetargetError(f"profile {profile.name!r}: the {middle} actuator must turn about x (the hinge), "
                                f"not {ma[0].axis}")
        self.actuators = ra + ma + ea
        self.actuator_names = [a.name for a in self.actuators]
        self._axes = (rx, mx, ex)
        ro, rlo, rhi, self.root_missing = _completed(ra, rx)
        eo, elo, ehi, self.end_missing = _completed(ea, ex)
        hinge = ma[0]
        hl = (hinge.lower, hinge.upper) if hinge.axis_sign > 0 else (-hinge.upper, -hinge.lower)
        super().__init__(profile.skeleton, root, middle, end, orders=(ro, eo), root_limits=(rlo, rhi),
                         end_limits=(elo, ehi), hinge_limits=hl, projection=projection, side=side, workers=workers,
                         backend=backend)
        self._signs = [np.array([a.axis_sign for a in acts]) for acts in (ra, ma, ea)]

    # --- solving -------------------------------------------------------------------------------------------
    def solve(self, targets, orientations=None, *, aim=None, axis=None, swivel=None, reference=None, base=None):
        if (orientations is not None or aim is not None) and self.end_missing > 1:
            raise RetargetError(f"{self.names[2]} has {3 - self.end_missing} actuator(s) in profile "
                                f"{self.profile.name!r}: an end orientation needs at least two")
        q, info = super().solve(targets, orientations, aim=aim, axis=axis, swivel=swivel, reference=reference,
                                base=base)
        ang = np.asarray(info.angles)
        parts = []
        for slot, (axes, sign) in enumerate(zip(self._axes, self._signs)):
            parts.append(ang[..., slot, :len(axes)] * sign)
        info.actuators = np.concatenate(parts, axis=-1)
        return q, info

    # --- servo angles ----------------------------------------------------------------------------------------
    def rotations(self, actuators) -> np.ndarray:
        """Servo angles (N, A) in :attr:`actuator_names` order -> local joint rotations (N, 3, 4) quaternions."""
        x = np.asarray(actuators, float)
        single = x.ndim == 1
        x = x.reshape(-1, len(self.actuators))
        mats, col = [], 0
        for axes, sign in zip(self._axes, self._signs):
            m = np.broadcast_to(np.eye(3), (x.shape[0], 3, 3))
            for k, s in zip(axes, sign):
                m = m @ axis_matrix(k, s * x[:, col])
                col += 1
            mats.append(m)
        q = matrix_to_quat(np.stack(mats, axis=1))
        return q[0] if single else q

    def forward_actuators(self, actuators, base=None) -> np.ndarray:
        """Servo angles (N, A) -> end-joint positions (N, 3), base frame (or world with ``base``)."""
        return self.forward(self.rotations(actuators), base)

    def end_rotation(self, actuators) -> np.ndarray:
        """Servo angles (N, A) -> end-joint orientations (N, 3, 3) in the base frame."""
        m = quat_to_matrix(self.rotations(actuators))
        return m[..., 0, :, :] @ m[..., 1, :, :] @ m[..., 2, :, :]
