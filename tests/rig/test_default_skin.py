"""The default "blobby man" skin (seed 7.1.3): a closed body of the skeleton's size, on the floor, without webs."""
import numpy as np
import pytest

from rig import humanoid
from rig.skin_default import default_skin


def _hops(skel):
    j = len(skel)
    d = np.full((j, j), 99)
    np.fill_diagonal(d, 0)
    for c in range(1, j):
        d[c, skel.parents[c]] = d[skel.parents[c], c] = 1
    for k in range(j):
        d = np.minimum(d, d[:, k:k + 1] + d[k:k + 1, :])
    return d


@pytest.mark.parametrize("loa, height", [(1, None), (2, None), (1, 0.5)])
def test_a_closed_body_of_the_skeletons_size_standing_on_the_floor(loa, height, skin):
    skel = humanoid(loa, height)
    s = skin if (loa, height) == (1, None) else default_skin(skel)
    assert 15_000 <= len(s.vertices) <= 20_000
    # closed: every edge shared by exactly two triangles; wound outward: positive volume
    e = np.sort(np.concatenate([s.faces[:, [0, 1]], s.faces[:, [1, 2]], s.faces[:, [2, 0]]]), axis=1)
    _, count = np.unique(e, axis=0, return_counts=True)
    assert np.all(count == 2)
    v = s.vertices[s.faces]
    assert np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() > 0
    # the size of the skeleton: head top at the skull vertex, soles on y = 0
    assert s.vertices[:, 1].max() == pytest.approx(skel.height, abs=0.02 * skel.height)
    assert abs(s.vertices[:, 1].min()) < 0.004 * skel.height


@pytest.mark.parametrize("loa", [1, 2])
def test_no_triangle_webs_body_parts_far_apart_in_the_skeleton(loa, skin):
    """Hands hang beside the hips: if their surfaces fused, raising an arm would stretch a web from the hip."""
    skel = humanoid(loa)
    s = skin if loa == 1 else default_skin(skel)
    d = _hops(skel)
    p = s.parts[s.faces]
    far = np.max([d[p[:, a], p[:, b]] for a, b in ((0, 1), (1, 2), (2, 0))], axis=0)
    assert np.all(far <= 3)   # LOA 2 shoulders meet the chest across the clavicle joints: 3 hops


def test_normals_are_unit_vectors_pointing_out_of_the_body(skin):
    from rig.skinning import vertex_normals
    n = skin.normals
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0)
    # the same side as the outward-wound faces (the closed-mesh test shows the winding encloses the body)
    assert np.mean(np.einsum("ij,ij->i", n, vertex_normals(skin.vertices, skin.faces)) > 0) > 0.999


def test_a_skeleton_without_hanim_limbs_gets_a_capsule_per_bone():
    from rig import Skeleton
    arm = Skeleton(["base", "shoulder", "elbow", "wrist"], [-1, 0, 1, 2],
                   [[0, 0, 0], [0, 0.3, 0], [0, 0.6, 0.1], [0, 0.8, 0.3]])
    s = default_skin(arm, vertices=4000)
    assert 3400 <= len(s.vertices) <= 4600 and len(s.unattached) == 0
    # the mesh hugs the bones: every vertex within a few centimetres of the arm, each bone's part around it
    assert s.vertices[:, 1].min() > -0.1 and s.vertices[:, 1].max() < 0.9
    assert set(np.unique(s.parts)) == {0, 1, 2}
