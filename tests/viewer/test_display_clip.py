"""What the preview does to a motion file before showing it: H-Anim names, metres, feet on the floor."""
import numpy as np
import pytest

from rig import Clip, Skeleton, humanoid
from rig.bvh import read_bvh, write_bvh
from rig.namemaps import BUILTIN
from rig.rotation import quat_from_euler
from rig.skin_default import default_skin
from viewer.scene import display_clip

CMU = {v: k for k, v in BUILTIN["cmu"].items()}
INCH = 0.0254


@pytest.fixture
def cmu_t_pose_bvh(tmp_path):
    """A T-posed body with CMU joint names, in inches, its root at the origin (feet below the floor)."""
    h = humanoid(1)
    rot = Clip.rest(h).rotations[0]
    rot[h.index("l_shoulder")] = quat_from_euler([0, 0, np.pi / 2], "XYZ")
    rot[h.index("r_shoulder")] = quat_from_euler([0, 0, -np.pi / 2], "XYZ")
    centres = Clip(h, rot[None], h.centers[:1], 30).positions()[0]
    centres = (centres - h.centers[0]) / INCH
    names = [CMU.get(n, n) for n in h.names]
    skel = Skeleton(names, h.parents, centres, sites=[type(s)(s.name, s.joint, s.offset / INCH) for s in h.sites])
    clip = Clip.rest(skel, frames=2)
    path = tmp_path / "cmu_t.bvh"
    write_bvh(clip, path)
    return path


def test_a_cmu_bvh_in_inches_is_shown_as_an_hanim_body_in_metres_on_the_floor(cmu_t_pose_bvh):
    clip, notes = display_clip(read_bvh(cmu_t_pose_bvh))
    assert "l_elbow" in clip.skeleton and "LeftForeArm" not in clip.skeleton
    assert clip.skeleton.height == pytest.approx(1.75, rel=1e-6)
    lowest = np.concatenate([clip.positions(), clip.site_positions()], axis=1)[..., 1].min()
    assert lowest == pytest.approx(0.0, abs=1e-9)
    assert len(notes) == 3 and any("cmu" in n for n in notes)
    body = default_skin(clip.skeleton)
    assert body.vertices[:, 0].max() > 0.7          # the arms stretch out sideways, as the file has them
    assert len(body.unattached) == 0


def test_an_hanim_clip_in_metres_is_left_as_it_is(skeleton):
    clip = Clip.rest(skeleton, frames=2)
    shown, notes = display_clip(clip)
    assert notes == []
    assert np.allclose(shown.positions(), clip.positions())
