"""`marionette render` and `marionette preview` end to end, as a user runs them (no display here)."""
import imageio.v2 as imageio
import imageio.v3 as iio
import numpy as np
import pytest

from marionette.cli import main
from rig.bvh import write_bvh

from tests.bodies import posed_clip


@pytest.fixture(scope="module")
def walk_bvh(tmp_path_factory, skeleton):
    path = tmp_path_factory.mktemp("clips") / "walk.bvh"
    write_bvh(posed_clip(skeleton, frames=6), path)
    return path


def test_render_gif_has_the_selected_frames_at_the_asked_size(tmp_path, walk_bvh, capsys):
    out = tmp_path / "walk.gif"
    assert main(["render", str(walk_bvh), "--out", str(out), "--size", "96x72", "--frames", "1:4"]) == 0
    frames = iio.imread(out)
    assert frames.shape[:3] == (3, 72, 96)
    assert np.abs(frames[0].astype(int) - frames[2].astype(int)).max() > 50   # the body moved
    said = capsys.readouterr().out
    assert "3 frame(s) 96x72" in said and "OpenGL" in said          # what was written and on which renderer


def test_render_mp4_and_numbered_pngs(tmp_path, walk_bvh):
    mp4 = tmp_path / "walk.mp4"
    assert main(["render", str(walk_bvh), "--out", str(mp4), "--size", "96x72", "--frames", "0:3"]) == 0
    reader = imageio.get_reader(mp4)
    assert sum(1 for _ in reader) == 3 and reader.get_meta_data()["fps"] == pytest.approx(30)
    png = tmp_path / "frame.png"
    assert main(["render", str(walk_bvh), "--out", str(png), "--size", "96x72", "--frames", "4:6",
                 "--method", "dqs", "--layers", "skin"]) == 0
    assert sorted(p.name for p in tmp_path.glob("frame_*.png")) == ["frame_0004.png", "frame_0005.png"]
    one, side = tmp_path / "one.png", tmp_path / "side.png"
    assert main(["render", str(walk_bvh), "--out", str(one), "--size", "96x72", "--frames", "2"]) == 0
    assert imageio.imread(one).shape == (72, 96, 3)
    assert main(["render", str(walk_bvh), "--out", str(side), "--size", "96x72", "--frames", "2",
                 "--view", "side"]) == 0
    assert np.abs(imageio.imread(side).astype(int) - imageio.imread(one).astype(int)).max() > 50


@pytest.mark.parametrize("args, message", [
    (["--size", "640by480"], "--size must look like 640x480"),
    (["--frames", "9:12"], "selects no frame"),
    (["--layers", "skin,hair"], "unknown layer 'hair'"),
    (["--skin", "body.obj"], "--skin 'body.obj'"),
    (["--method", "fast"], "lbs or dqs"),
    (["--view", "top"], "unknown view 'top'"),
])
def test_bad_render_options_give_one_line_and_status_2(tmp_path, walk_bvh, capsys, args, message):
    out = tmp_path / "x.gif"
    assert main(["render", str(walk_bvh), "--out", str(out), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not out.exists()


def test_unknown_output_type_and_missing_clip(tmp_path, walk_bvh, capsys):
    assert main(["render", str(walk_bvh), "--out", str(tmp_path / "x.avi")]) == 2
    assert "use .png, .gif or .mp4" in capsys.readouterr().err
    assert main(["render", str(tmp_path / "none.bvh"), "--out", str(tmp_path / "x.gif")]) == 2
    assert "none.bvh" in capsys.readouterr().err


def test_preview_without_a_display_says_so_and_writes_a_file(tmp_path, walk_bvh, capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    out = tmp_path / "preview.gif"
    assert main(["preview", "--live", "--out", str(out), "--size", "64x48", "--seconds", "0.3"]) == 0
    err = capsys.readouterr().err
    assert "no display" in err and "live loop:" in err          # frames came through retarget's realtime loop
    ticks = int(err.split("live loop: ")[1].split()[0])
    # written to a file, the loop runs on a simulated clock: every tick of 0.3 s at 30 Hz, one picture each
    assert iio.imread(out).shape[0] == ticks == 9
    assert main(["preview", str(walk_bvh), "--out", str(out), "--size", "64x48"]) == 0
    assert iio.imread(out).shape[0] == 6
    assert main(["preview"]) == 2


def test_render_with_an_x3d_skin_and_a_gltf_with_a_weightless_vertex(tmp_path, walk_bvh, skin, skeleton, capsys):
    from rig.gltf import write_gltf
    from rig.skin import Skin
    from rig.x3d import write_x3d
    x3d = tmp_path / "body.x3d"
    write_x3d(skeleton, x3d, skin)
    assert main(["render", str(walk_bvh), "--out", str(tmp_path / "a.png"), "--size", "96x72", "--frames", "1",
                 "--skin", str(x3d)]) == 0
    holed = Skin(skin.vertices, skin.faces, skin.joints.copy(), skin.weights.copy(), skeleton=skeleton)
    holed.weights[5] = 0.0
    glb = tmp_path / "holed.glb"
    write_gltf(holed, glb)
    assert main(["render", str(walk_bvh), "--out", str(tmp_path / "b.png"), "--size", "96x72", "--frames", "1",
                 "--skin", str(glb)]) == 0
    assert "1 vertices of" in capsys.readouterr().err


def test_a_100_hz_clip_becomes_a_50_fps_gif(tmp_path, skeleton, capsys):
    from PIL import Image
    bvh = tmp_path / "fast.bvh"
    write_bvh(posed_clip(skeleton, frames=10, rate=100.0), bvh)
    out = tmp_path / "fast.gif"
    assert main(["render", str(bvh), "--out", str(out), "--size", "64x48"]) == 0
    assert "keeping 1 frame in 2" in capsys.readouterr().err
    gif = Image.open(out)
    assert gif.n_frames == 5 and gif.info["duration"] == 20
