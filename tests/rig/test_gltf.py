"""glTF 2.0 import: a skinned character the test writes (Mixamo joint names), read back and driven by H-Anim."""
import numpy as np
import pytest

from rig import Clip, RigError, Skeleton, humanoid
from rig.gltf import read_gltf, write_gltf
from rig.namemaps import BUILTIN
from rig.rotation import quat_from_euler
from rig.skin_default import default_skin
from rig.skinning import lbs

from tests.bodies import posed_clip

MIXAMO = {v: k for k, v in BUILTIN["mixamo"].items()}


def mixamo_names(skel):
    return [f"mixamorig:{MIXAMO[n]}" if n in MIXAMO else n for n in skel.names]


def test_a_written_character_reads_back_with_hanim_names_and_its_own_weights(tmp_path, skin, skeleton):
    path = tmp_path / "character.glb"
    write_gltf(skin, path, names=mixamo_names(skeleton))
    got = read_gltf(path)
    assert got.skeleton.names == skeleton.names          # mixamorig:LeftForeArm -> l_elbow ...
    assert np.array_equal(got.joints, skin.joints)
    assert np.abs(got.weights - skin.weights).max() < 1e-6
    assert np.abs(got.vertices - skin.vertices).max() < 1e-6
    assert np.array_equal(got.faces, skin.faces)


def test_imported_character_moves_like_the_original(tmp_path, skin, skeleton):
    path = tmp_path / "character.gltf"
    write_gltf(skin, path, names=mixamo_names(skeleton))
    got = read_gltf(path)
    clip = posed_clip(skeleton, frames=3)
    a = lbs(skin.vertices, skin.joints, skin.weights, skin.matrices(skeleton, clip.rotations, clip.root_position))
    b = lbs(got.vertices, got.joints, got.weights, got.matrices(skeleton, clip.rotations, clip.root_position))
    assert np.abs(a - b).max() < 1e-5


def test_a_t_posed_character_is_driven_by_an_arms_down_clip(tmp_path):
    hanim = humanoid(1)
    raise_arms = Clip.rest(hanim).rotations[0]
    raise_arms[hanim.index("l_shoulder")] = quat_from_euler([0, 0, np.pi / 2], "XYZ")
    raise_arms[hanim.index("r_shoulder")] = quat_from_euler([0, 0, -np.pi / 2], "XYZ")
    t_pose = Skeleton(hanim.names, hanim.parents, Clip(hanim, raise_arms[None], hanim.centers[:1], 30).positions()[0])
    character = default_skin(t_pose)
    hand = np.flatnonzero(character.parts == t_pose.index("l_radiocarpal"))
    assert character.vertices[hand, 0].min() > 0.6      # arms out to the side in the file
    path = tmp_path / "t_pose.glb"
    write_gltf(character, path, names=mixamo_names(t_pose))
    got = read_gltf(path)
    rest = Clip.rest(hanim)
    posed = lbs(got.vertices, got.joints, got.weights, got.matrices(hanim, rest.rotations, rest.root_position))[0]
    tip = hanim.centers[hanim.index("l_radiocarpal")]
    assert np.all(np.abs(posed[hand, 0] - tip[0]) < 0.08)  # hanging at the side like the H-Anim rest pose
    assert posed[hand, 1].max() < tip[1] + 0.05


def test_a_broken_or_missing_file_is_refused_naming_it(tmp_path):
    bad = tmp_path / "broken.glb"
    bad.write_bytes(b"glTF not really")
    with pytest.raises(RigError, match="broken.glb"):
        read_gltf(bad)
    with pytest.raises(RigError, match="no such"):
        read_gltf(tmp_path / "missing.glb")


def test_a_z_up_centimetre_armature_is_read_in_metres_y_up(tmp_path, skin, skeleton):
    """Exporters often hang the rig under a node turned to Z-up and scaled to centimetres."""
    import pygltflib

    from rig.rotation import axis_matrix
    armature = np.eye(4)
    armature[:3, :3] = axis_matrix(0, -np.pi / 2) * 0.01
    path = tmp_path / "exported.glb"
    write_gltf(skin, path, names=mixamo_names(skeleton), armature=armature)
    stored = pygltflib.GLTF2().load(str(path)).accessors[0]
    assert max(stored.max) > 100              # the file's own numbers really are centimetres
    got = read_gltf(path)
    assert got.skeleton.names == skeleton.names
    assert np.abs(got.skeleton.centers - skeleton.centers).max() < 1e-6
    assert np.abs(got.vertices - skin.vertices).max() < 1e-5
