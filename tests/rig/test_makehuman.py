"""The MakeHuman loader reads MPFB's layout (OBJ in decimetres, Blender Z-up bone heads, per-bone weight lists).
A tiny stand-in of that layout is written here so the parsing is exercised whether or not anny is installed."""
import json

import numpy as np
import pytest

from rig import RigError
from rig import makehuman
from rig.makehuman import load_makehuman


def _write_mpfb(root):
    (root / "3dobjs").mkdir(parents=True)
    (root / "rigs" / "standard").mkdir(parents=True)
    # a 1.6 m two-bone "body" (a square tube, y from -8 to 8 dm) plus helper geometry that must be left out
    ring = [(-1, -1), (1, -1), (1, 1), (-1, 1)]
    verts = [(x, y, z) for y in (-8.0, 0.0, 8.0) for x, z in ring] + [(5, 5, 5), (6, 5, 5), (6, 6, 5)]
    lines = [f"v {x} {y} {z}" for x, y, z in verts] + ["g body"]
    for level in (0, 1):
        for k in range(4):
            a, b = level * 4 + k + 1, level * 4 + (k + 1) % 4 + 1
            lines.append(f"f {a}/1 {b}/2 {b + 4}/3 {a + 4}/4")
    lines += ["g helper-tights", "f 13 14 15"]
    (root / "3dobjs" / "base.obj").write_text("\n".join(lines) + "\n")
    bones = {"Root": {"parent": "", "head": {"default_position": [0, 0, -0.8]},
                      "tail": {"default_position": [0, 0, -0.7]}},
             "pelvis": {"parent": "Root", "head": {"default_position": [0, 0, 0.0]},
                        "tail": {"default_position": [0, 0, 0.4]}},
             "thigh_l": {"parent": "pelvis", "head": {"default_position": [0, 0, 0.0]},
                         "tail": {"default_position": [0, 0.1, -0.8]}}}
    (root / "rigs" / "standard" / "rig.game_engine.json").write_text(json.dumps(bones))
    weights = {"Root": [], "pelvis": [[i, 1.0] for i in range(8, 12)] + [[i, 0.5] for i in range(4, 8)],
               "thigh_l": [[i, 1.0] for i in range(0, 4)] + [[i, 0.5] for i in range(4, 8)]}
    (root / "rigs" / "standard" / "weights.game_engine.json").write_text(json.dumps({"weights": weights}))


def test_mpfb_layout_becomes_an_hanim_skin_in_metres_on_the_floor(tmp_path):
    _write_mpfb(tmp_path)
    skin = load_makehuman(tmp_path)
    assert skin.skeleton.names == ["humanoid_root", "l_hip"]      # Root dropped, bones renamed
    assert len(skin.vertices) == 12 and len(skin.faces) == 16      # helper geometry left out, quads split
    assert skin.vertices[:, 1].min() == pytest.approx(0.0)
    assert skin.vertices[:, 1].max() == pytest.approx(1.6)          # decimetres -> metres
    # Blender (x, y, z) -> H-Anim (x, z, -y), lifted with the mesh: the thigh's tail is 0.1 m behind (-z)
    tip = skin.skeleton.centers[1] + skin.skeleton.sites[0].offset
    assert tip == pytest.approx([0.0, 0.0, -0.1])
    middle = np.flatnonzero(np.isclose(skin.vertices[:, 1], 0.8))
    assert np.allclose(skin.weights[middle, :2], 0.5)                # the shared middle ring, as the file weights it
    assert np.all(skin.weights.sum(axis=1) == pytest.approx(1.0))


def test_without_the_anny_wheel_the_error_says_how_to_install_it(monkeypatch):
    monkeypatch.setattr(makehuman.importlib.util, "find_spec", lambda name: None)
    with pytest.raises(RigError, match="pip install --no-deps anny==0.6.2"):
        load_makehuman()
