"""The muscle layer (seed 7.5.2, Fig 7.18): the upper arm bulges as the elbow flexes."""
import numpy as np
import pytest

from rig import Clip, RigError
from rig.muscle import ActionLine, attach_muscles, default_lines
from rig.rotation import quat_from_euler
from rig.skin_default import default_skin
from rig.skinning import lbs


@pytest.fixture(scope="module")
def arm(skeleton):
    s = default_skin(skeleton)
    attach_muscles(s)
    return s


def _girth(skin, skeleton, flexion, muscles=True):
    """Mean distance (m) of the front of the left upper arm's mid-belly ring from the humerus axis, posed."""
    sh, el = skeleton.index("l_shoulder"), skeleton.index("l_elbow")
    rot = Clip.rest(skeleton).rotations
    rot[0, el] = quat_from_euler([-flexion, 0, 0], "XYZ")
    m = skin.matrices(skeleton, rot)
    off = skin.muscles.displacement(m)[0] if muscles else 0.0
    posed = lbs(skin.vertices + off, skin.joints, skin.weights, m[0])
    a, b = skeleton.centers[sh], skeleton.centers[el]
    axis = (b - a) / np.linalg.norm(b - a)
    rest = skin.vertices - a
    t = rest @ axis / np.linalg.norm(b - a)
    ring = np.flatnonzero((skin.parts == sh) & (np.abs(t - 0.55) < 0.04))
    # the upper arm does not move when only the elbow bends, so the posed ring is measured in place
    r = posed[ring] - a
    radial = r - np.outer(r @ axis, axis)
    return np.linalg.norm(radial, axis=1).mean()


def test_upper_arm_girth_grows_with_elbow_flexion(arm, skeleton):
    g = [_girth(arm, skeleton, np.radians(a)) for a in (0, 45, 90, 130)]
    assert all(b > a for a, b in zip(g, g[1:]))
    assert g[-1] - g[0] > 0.002          # a visible bulge: millimetres on a ~5 cm arm
    plain = [_girth(arm, skeleton, np.radians(a), muscles=False) for a in (0, 130)]
    assert abs(plain[1] - plain[0]) < 2e-4  # without the muscle layer the upper arm keeps its girth


def test_action_line_forces_rise_as_it_shortens(arm, skeleton):
    layer = arm.muscles
    biceps = [a.name for a in layer.lines].index("l_biceps")
    triceps = [a.name for a in layer.lines].index("l_triceps")
    rot = Clip.rest(skeleton).rotations
    rot[0, skeleton.index("l_elbow")] = quat_from_euler([-np.radians(110), 0, 0], "XYZ")
    act = layer.activation(arm.matrices(skeleton, rot))[0]
    assert act[biceps].max() > 0.1     # shortened: fields up, skin bumps
    assert act[triceps].min() < 0.0    # lengthened: fields down, skin relaxes
    rest = layer.control_points(arm.matrices(skeleton, Clip.rest(skeleton).rotations))[0, biceps]
    assert np.allclose(rest[0], layer.lines[biceps].origin) and np.allclose(rest[-1], layer.lines[biceps].insertion)


def test_default_lines_cover_both_arms_and_legs(skeleton):
    names = {a.name for a in default_lines(skeleton)}
    assert {"l_biceps", "r_biceps", "l_hamstrings", "r_gastrocnemius"} <= names


def test_an_action_line_needs_an_inner_control_point(arm, skeleton):
    bad = ActionLine("x", "l_shoulder", skeleton.centers[8], "l_elbow", skeleton.centers[9], points=2)
    with pytest.raises(RigError, match="control points"):
        attach_muscles(arm, [bad])
    attach_muscles(arm)
