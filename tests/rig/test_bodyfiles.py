"""The seed XML skeleton format and X3D HAnimHumanoid: round trips, real-looking files, and bad input."""
import numpy as np
import pytest

from rig import Clip, RigError, humanoid
from rig.formats import read_clip, read_skeleton, write_clip
from rig.seedxml import write_seed_xml
from rig.skin import Skin
from rig.x3d import read_x3d_with_skin, write_x3d


def _same_skeleton(a, b):
    idx = b.indices(a.names)
    assert [b.names[i] for i in idx] == a.names
    assert [a.names[p] if p >= 0 else None for p in a.parents] == \
        [b.names[b.parents[i]] if b.parents[i] >= 0 else None for i in idx]
    assert np.allclose(b.centers[idx], a.centers, atol=1e-9)
    assert np.allclose(b.lower[idx], a.lower, atol=1e-8) and np.allclose(b.upper[idx], a.upper, atol=1e-8)
    sa = {s.name: p for s, p in zip(a.sites, a.site_positions())}
    sb = {s.name: p for s, p in zip(b.sites, b.site_positions())}
    assert sa.keys() == sb.keys() and all(np.allclose(sa[k], sb[k], atol=1e-9) for k in sa)


@pytest.mark.parametrize("ext", ["xml", "x3d", "bvh"])
def test_skeleton_round_trips_through_every_format(tmp_path, ext):
    s = humanoid(2)
    write_clip(read_clip_from(s), tmp_path / f"s.{ext}")
    back = read_skeleton(tmp_path / f"s.{ext}")
    if ext == "bvh":  # BVH has no limits or segments; joints and centres survive
        idx = back.indices(s.names)
        assert np.allclose(back.centers[idx], s.centers)
    else:
        _same_skeleton(s, back)
        assert back.segments[back.index("l_knee")] == "l_calf"


def read_clip_from(s):
    from rig import Clip
    return Clip.rest(s)


def test_x3d_uses_hanim_def_names_and_keeps_skin_weights(tmp_path):
    s = humanoid(1)
    v = np.array([[0.1, 0.5, 0.0], [0.1, 0.45, 0.02], [0.12, 0.48, 0.0], [0.2, 1.2, 0.0]])
    skin = Skin(v, [[0, 1, 2], [0, 2, 3]], [[s.index("l_knee"), s.index("l_hip"), 0, 0]] * 3 +
                [[s.index("l_elbow"), 0, 0, 0]], [[0.7, 0.3, 0, 0]] * 3 + [[1.0, 0, 0, 0]])
    write_x3d(s, tmp_path / "h.x3d", skin)
    text = (tmp_path / "h.x3d").read_text()
    assert 'DEF="hanim_loa1_l_knee"' in text and 'USE="hanim_loa1_l_knee"' in text
    back, bskin = read_x3d_with_skin(tmp_path / "h.x3d")
    _same_skeleton(s, back)
    assert np.allclose(bskin.vertices, v) and bskin.faces.tolist() == [[0, 1, 2], [0, 2, 3]]
    w = {(back.names[j], round(x, 6)) for j, x in zip(bskin.joints[0], bskin.weights[0]) if x > 0}
    assert w == {("l_knee", 0.7), ("l_hip", 0.3)}


HAND_WRITTEN_X3D = """<?xml version="1.0" encoding="UTF-8"?>
<X3D profile="Immersive" version="3.3"><Scene>
<HAnimHumanoid DEF="Kid" name="Kid" version="2.0">
  <HAnimJoint containerField="skeleton" DEF="Kid_HumanoidRoot" name="HumanoidRoot" center="0 0.6 0">
    <HAnimSegment DEF="Kid_sacrum" name="sacrum"><Transform><Shape/></Transform></HAnimSegment>
    <HAnimJoint DEF="Kid_l_hip" name="l_hip" center="0.07 0.6 0" llimit="-2 -0.5 -0.5" ulimit="0.5 0.5 0.8">
      <HAnimJoint DEF="Kid_l_knee" name="l_knee" center="0.07 0.32 0">
        <HAnimJoint DEF="Kid_l_ankle" name="l_ankle" center="0.07 0.05 0">
          <HAnimSegment name="l_talus"><HAnimSite DEF="Kid_l_heel" name="l_heel" translation="0.07 0 -0.04"/></HAnimSegment>
        </HAnimJoint>
      </HAnimJoint>
    </HAnimJoint>
  </HAnimJoint>
  <HAnimJoint USE="Kid_HumanoidRoot" containerField="joints"/>
</HAnimHumanoid></Scene></X3D>
"""


def test_hand_written_x3d_with_1x_names(tmp_path):
    (tmp_path / "kid.x3d").write_text(HAND_WRITTEN_X3D)
    s = read_skeleton(tmp_path / "kid.x3d")
    assert s.names == ["HumanoidRoot", "l_hip", "l_knee", "l_ankle"]
    assert s.index("humanoid_root") == 0 and s.index("l_talocrural") == 3
    assert np.allclose(s.lower[1], [-2, -0.5, -0.5])
    assert np.allclose(s.site_positions()[0], [0.07, 0, -0.04])


@pytest.mark.parametrize("name, text, line, words", [
    ("broken.xml", "<Humanoid name=\"x\">\n  <Joint name=\"root\" center=\"0 1 0\">\n  </Segment>\n</Humanoid>\n", 3,
     "malformed XML: mismatched tag"),
    ("nocenter.xml", '<Humanoid name="x">\n  <Joint name="root">\n  </Joint>\n</Humanoid>\n', 2, "has no center"),
    ("short.xml", '<Humanoid>\n<Joint name="root"\n center="0 1">\n</Joint>\n</Humanoid>\n', 2,
     "center needs 3 numbers"),
    ("bogus.xml", '<Humanoid>\n<Joint name="root" center="0 1 0">\n<Bone/>\n</Joint>\n</Humanoid>\n', 3,
     "unknown element <Bone>"),
    ("nohum.x3d", '<X3D>\n<Scene/>\n</X3D>\n', 1, "no <HAnimHumanoid>"),
    ("weights.x3d", '<X3D><Scene>\n<HAnimHumanoid name="h">\n<HAnimJoint name="r" center="0 0 0"\n'
                    ' skinCoordIndex="0 1" skinCoordWeight="1"/>\n</HAnimHumanoid></Scene></X3D>', 3,
     "2 skinCoordIndex values but 1 skinCoordWeight"),
    ("nan.xml", '<Humanoid>\n<Joint name="root" center="0 NaN 0">\n</Joint>\n</Humanoid>\n', 2,
     "<Joint> center: nan is not a finite number"),
    ("inf.xml", '<Humanoid>\n<Joint name="root" center="0 1 0" llimit="-inf 0 0">\n</Joint>\n</Humanoid>\n', 2,
     "llimit: -inf is not a finite number"),
    ("digits.xml", '<Humanoid>\n<Joint name="root" center="0 \u0661 0">\n</Joint>\n</Humanoid>\n', 2,
     "is not a list of numbers"),
    ("huge.xml", '<Humanoid>\n<Joint name="root" center="0 1e300 0">\n</Joint>\n</Humanoid>\n', 2, "too large"),
    ("site.xml", '<Humanoid>\n<Joint name="root" center="0 1 0"><Segment name="s">\n'
                 '<Site name="top" translation="0 INF 0"/></Segment></Joint>\n</Humanoid>\n', 3, "inf is not a finite"),
    ("nan.x3d", '<X3D><Scene>\n<HAnimHumanoid name="h">\n<HAnimJoint name="r" center="nan 0 0"/>\n'
                '</HAnimHumanoid></Scene></X3D>', 3, "<HAnimJoint> center: nan is not a finite number"),
    ("skin.x3d", '<X3D><Scene>\n<HAnimHumanoid name="h">\n<HAnimJoint name="r" center="0 0 0"\n'
                 ' skinCoordIndex="0" skinCoordWeight="nan"/>\n</HAnimHumanoid></Scene></X3D>', 3,
     "skinCoordWeight: nan is not a finite"),
])
def test_bad_body_files_name_file_line_and_problem(tmp_path, name, text, line, words):
    (tmp_path / name).write_text(text)
    with pytest.raises(RigError, match=words) as e:
        read_skeleton(tmp_path / name)
    assert e.value.file.endswith(name) and e.value.line == line


def test_missing_files_and_unknown_extensions(tmp_path):
    for f in ("gone.xml", "gone.x3d", "gone.bvh"):
        with pytest.raises(RigError, match="no such file"):
            read_clip(tmp_path / f)
    with pytest.raises(RigError, match="unknown file type '.fbx'"):
        read_skeleton(tmp_path / "a.fbx")


def test_seed_xml_reads_what_the_seed_describes(tmp_path):
    write_seed_xml(humanoid(1), tmp_path / "loa1.xml")
    text = (tmp_path / "loa1.xml").read_text()
    assert text.count("<Joint ") == 18 and '<Segment name="l_thigh">' in text


def _nested(kind: str, depth: int) -> str:
    """A seed XML or X3D skeleton whose joints hang one below the other, ``depth`` deep, one joint a line."""
    tag = "Joint" if kind == "xml" else "HAnimJoint"
    opening = "".join(f'<{tag} name="j{i}" center="0 {i} 0">\n' for i in range(depth)) + f"</{tag}>\n" * depth
    if kind == "xml":
        return f'<Humanoid name="deep">\n{opening}</Humanoid>\n'
    return f'<X3D><Scene>\n<HAnimHumanoid name="deep">\n{opening}</HAnimHumanoid></Scene></X3D>\n'


@pytest.mark.parametrize("kind", ["xml", "x3d"])
def test_deep_hierarchies_round_trip_and_deeper_ones_are_refused(tmp_path, kind):
    from rig.errors import MAX_DEPTH
    from rig.xmlnodes import WRAPPER_DEPTH
    first = 2 if kind == "xml" else 3  # the line of j0
    (tmp_path / f"deep.{kind}").write_text(_nested(kind, MAX_DEPTH))
    skel = read_skeleton(tmp_path / f"deep.{kind}")
    assert len(skel) == MAX_DEPTH and skel.parents[-1] == MAX_DEPTH - 2
    write_clip(read_clip(tmp_path / f"deep.{kind}"), tmp_path / f"again.{kind}")
    _same_skeleton(skel, read_skeleton(tmp_path / f"again.{kind}"))
    tag = "Joint" if kind == "xml" else "HAnimJoint"
    (tmp_path / f"deeper.{kind}").write_text(_nested(kind, MAX_DEPTH + 1))
    with pytest.raises(RigError, match=f"joint 'j{MAX_DEPTH}' is nested more than {MAX_DEPTH} levels") as e:
        read_skeleton(tmp_path / f"deeper.{kind}")
    assert e.value.line == first + MAX_DEPTH and str(e.value).startswith(str(tmp_path / f"deeper.{kind}"))
    # far deeper: the XML reader stops at the element, before any tree is built
    (tmp_path / f"deepest.{kind}").write_text(_nested(kind, 100_000))
    with pytest.raises(RigError, match=f"<{tag}> is nested more than {MAX_DEPTH + WRAPPER_DEPTH} levels") as e:
        read_skeleton(tmp_path / f"deepest.{kind}")


@pytest.mark.parametrize("kind", ["xml", "x3d"])
def test_xml_that_is_not_utf8_names_the_line_of_the_byte(tmp_path, kind):
    text = _nested(kind, 2).replace('name="j1"', 'name="h\xfcfte"')
    (tmp_path / f"latin.{kind}").write_bytes(text.encode("latin-1"))
    with pytest.raises(RigError, match="not UTF-8 text: byte 0xfc") as e:
        read_skeleton(tmp_path / f"latin.{kind}")
    assert e.value.line == text.split("\n").index(next(l for l in text.split("\n") if "\xfc" in l)) + 1
    # declared as Latin-1 it is a fine file
    (tmp_path / f"declared.{kind}").write_bytes(b'<?xml version="1.0" encoding="ISO-8859-1"?>\n' + text.encode("latin-1"))
    assert "h\xfcfte" in read_skeleton(tmp_path / f"declared.{kind}").names


@pytest.mark.parametrize("joint_attrs, faces, words", [
    ('skinCoordIndex="0 1.5" skinCoordWeight="1 1"', "0 1 2 -1", "skinCoordIndex holds 1.5, which is not an index"),
    ('skinCoordIndex="0 1" skinCoordWeight="1 -0.5"', "0 1 2 -1", "skinCoordWeight -0.5 is negative"),
    ('skinCoordIndex="0 7" skinCoordWeight="1 1"', "0 1 2 -1", "skinCoordIndex 7 is outside the 3 skin points"),
    ('skinCoordIndex="0" skinCoordWeight="1"', "0 1 -2 -1", "coordIndex holds -2, which is not an index"),
    ('skinCoordIndex="0" skinCoordWeight="1"', "0 1 2.5 -1", "coordIndex holds 2.5, which is not an index"),
])
def test_x3d_skin_indices_and_weights_are_checked(tmp_path, joint_attrs, faces, words):
    text = ('<X3D><Scene>\n<HAnimHumanoid name="h">\n'
            f'<HAnimJoint name="r" center="0 0 0" {joint_attrs}/>\n'
            '<Coordinate containerField="skinCoord" point="0 0 0 1 0 0 0 1 0"/>\n'
            f'<Shape containerField="skin"><IndexedFaceSet coordIndex="{faces}"/></Shape>\n'
            '</HAnimHumanoid></Scene></X3D>\n')
    (tmp_path / "s.x3d").write_text(text)
    with pytest.raises(RigError, match=words) as e:
        read_x3d_with_skin(tmp_path / "s.x3d")
    assert e.value.line in (3, 5) and "\n" not in str(e.value)


@pytest.mark.parametrize("ext", ["x3d", "xml"])
def test_a_name_xml_cannot_hold_is_refused_when_writing_not_after(tmp_path, ext):
    s = humanoid(0)
    s.names[0] = "root\x01"
    with pytest.raises(RigError, match=r"name 'root\\x01' holds '\\x01', which an XML file cannot store"):
        write_clip(Clip.rest(s), tmp_path / f"bad.{ext}")
    assert not (tmp_path / f"bad.{ext}").exists()
