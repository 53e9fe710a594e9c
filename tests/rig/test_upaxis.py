"""A Z-up file (Blender) stands up in the H-Anim frame: up on +Y, facing +Z, left on +X."""
import numpy as np
import pytest

from rig import Clip, RigError, Skeleton, humanoid
from rig.rotation import matrix_to_quat, quat_from_axis_angle, quat_to_matrix
from rig.upaxis import Z_UP_TO_Y_UP, detect_up, to_y_up

from tests.bodies import posed_clip


def _lay_down(clip):
    """The clip as Blender writes it: Z up, facing -Y."""
    r = Z_UP_TO_Y_UP.T
    s = clip.skeleton
    skel = Skeleton(list(s.names), s.parents, s.centers @ r.T, name=s.name)
    q = matrix_to_quat(r @ quat_to_matrix(clip.rotations) @ r.T)
    return Clip(skel, q, clip.root_position @ r.T, clip.rate)


def test_a_z_up_clip_is_turned_so_every_joint_is_where_the_y_up_clip_has_it():
    clip = posed_clip(humanoid(1))
    lying = _lay_down(clip)
    assert detect_up(lying.skeleton) == "z" and detect_up(clip.skeleton) == "y"
    up, axis = to_y_up(lying)
    assert axis == "z"
    assert np.allclose(up.positions(), clip.positions(), atol=1e-12)
    # the Blender convention: the head is on +Z, the toes on -Y, the left hip on +X
    s = lying.skeleton
    head, toe, hip = (s.centers[s.index(n)] for n in ("skullbase", "l_metatarsophalangeal", "l_hip"))
    assert head[2] > 1.5 and toe[1] < s.centers[s.index("l_talocrural")][1] and hip[0] > 0


def test_a_t_pose_wider_than_tall_still_reads_as_y_up():
    s = humanoid(1)
    clip = Clip(s, np.tile(quat_from_axis_angle([0, 0, 1], 0.0), (1, len(s), 1)), s.centers[:1], 30)
    wide = s.centers * [3.0, 1.0, 1.0]  # arms spread far beyond the height
    assert detect_up(Skeleton(list(s.names), s.parents, wide)) == "y"
    assert to_y_up(clip, "y")[0] is clip


def test_an_unknown_up_axis_is_a_one_line_error():
    with pytest.raises(RigError, match="up axis must be auto, y or z"):
        to_y_up(posed_clip(humanoid(1)), "x")
