"""The body: H-Anim skeletons, poses and clips, forward kinematics, body files and robot profiles.

Imports nothing of the other marionette packages.
"""
from .clip import Clip, Pose
from .errors import RigError
from .fk import forward_kinematics, joint_positions, site_positions
from .skeleton import Site, Skeleton, humanoid

__all__ = ["Clip", "Pose", "RigError", "Site", "Skeleton", "forward_kinematics", "humanoid", "joint_positions",
           "site_positions"]
