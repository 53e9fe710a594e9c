"""Live frames into the preview: the interface the realtime loop uses, and the window run headless (EGL)."""
import threading

import numpy as np
import pytest

from rig import Clip
from viewer import ViewerError
from viewer.live import FrameBox, LiveFrame, demo_motion, frames
from viewer.scene import LiveScene
from viewer.window import Player, run_window

from tests.bodies import posed_clip


def test_a_frame_box_hands_over_the_newest_frame_from_another_thread(skeleton):
    box = FrameBox()
    rest = Clip.rest(skeleton)
    assert box() is None

    def produce():
        for k in range(5):
            box.push(rest.rotations[0], rest.root_position[0] + [0, 0, 0.1 * k], time=k / 30)

    t = threading.Thread(target=produce)
    t.start()
    t.join()
    got = box()
    assert got.time == pytest.approx(4 / 30) and got.root_position[2] == pytest.approx(rest.root_position[0, 2] + 0.4)
    assert box() is None  # nothing new since


def test_frame_sources_accept_pairs_callables_and_live_frames(skeleton):
    rest = Clip.rest(skeleton)
    pair = (rest.rotations[0], rest.root_position[0])
    assert isinstance(next(frames([pair])), LiveFrame)
    assert next(frames(lambda: None)) is None
    with pytest.raises(ViewerError, match="frame source"):
        next(frames(3))
    with pytest.raises(ViewerError, match="pair"):
        next(frames([42]))


def test_live_scene_follows_the_pelvis_and_keeps_a_short_trail(skin, skeleton):
    scene = LiveScene(skin, skeleton, trail=10)
    motion = demo_motion(skeleton, seconds=1.0)
    cams = [scene.frame(f, 4 / 3)[1] for f in motion]
    assert len(cams) == 30
    assert len(scene.paths["l_ankle"]) == 10
    # the demo walks in place: the knees really bend
    assert np.ptp(scene.paths["l_ankle"][:, 1]) > 0.02
    state, _ = scene.frame(None, 4 / 3)  # no new frame: the last one again
    assert state.matrices.shape == (len(skeleton), 4, 4)


def test_the_window_runs_headless_for_a_clip_and_for_live_frames(skin, skeleton, tmp_path):
    import imageio.v2 as imageio
    shot = tmp_path / "window.png"
    n = run_window(skin, skeleton, clip=posed_clip(skeleton, frames=4), size=(64, 48), window="headless",
                   max_frames=3, snapshot=shot)
    assert n == 3
    img = imageio.imread(shot).astype(int)
    skin_tone = (img[..., 0] > img[..., 2] + 40)          # the body's warm colour, nowhere on floor or sky
    assert skin_tone[8:40, 20:44].sum() > 20
    box = FrameBox()
    rest = Clip.rest(skeleton)
    box.push(rest.rotations[0], rest.root_position[0])
    assert run_window(skin, skeleton, source=box, size=(64, 48), window="headless", max_frames=2) == 2


def test_player_pauses_steps_and_orbits(skin, skeleton):
    from viewer.scene import ClipScene
    p = Player(ClipScene(skin, posed_clip(skeleton, frames=4)), (64, 48))
    p.advance(1 / 30)
    assert p.index == 1
    p.toggle()
    p.advance(1.0)
    assert p.index == 1 and not p.playing
    p.step(-2)
    assert p.index == 3
    before = p.current()[1].eye
    p.orbit(100, 0)
    assert np.linalg.norm(p.current()[1].eye - before) > 0.5
