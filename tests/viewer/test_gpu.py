"""Headless EGL: the vertex shader skins exactly like the numpy reference, and frames show the body where FK says."""
import numpy as np
import pytest

from rig import Clip
from rig.muscle import attach_muscles
from rig.skinning import skin_vertices
from viewer.camera import project
from viewer.renderer import BACKGROUND, Renderer
from viewer.scene import ClipScene

from tests.bodies import posed_clip


@pytest.fixture(scope="module")
def muscled(skeleton):
    from rig.skin_default import default_skin
    s = default_skin(skeleton)
    attach_muscles(s)
    return s


@pytest.mark.parametrize("method", ["lbs", "dqs"])
def test_gpu_skinning_equals_numpy_within_10_micrometres(ctx, muscled, skeleton, method):
    clip = posed_clip(skeleton, frames=4)
    m = muscled.matrices(skeleton, clip.rotations, clip.root_position)
    offsets = muscled.muscles.displacement(m)
    assert np.abs(offsets).max() > 0.003  # the muscles really move vertices in this pose
    r = Renderer(muscled, (64, 48), method=method, ctx=ctx)
    try:
        for k in range(len(m)):
            gpu, gpu_n = r.skin_on_gpu(m[k], offsets[k])
            ref = skin_vertices(muscled, m[k], method, vertices=muscled.vertices + offsets[k])
            assert np.abs(gpu - ref).max() < 1e-5
            assert np.abs(gpu - muscled.vertices).max() > 0.05  # and it is not the rest mesh
    finally:
        r.release()


def _body_mask(img):
    return np.any(np.abs(img.astype(int) - np.round(np.array(BACKGROUND) * 255).astype(int)) > 6, axis=2)


def test_rendered_body_sits_where_forward_kinematics_puts_the_joints(ctx, skin, skeleton):
    clip = posed_clip(skeleton, frames=6)
    size = (320, 240)
    scene = ClipScene(skin, clip, layers=("skin",))
    r = Renderer(skin, size, ctx=ctx)
    fk = clip.positions()
    tips = clip.site_positions()
    try:
        for k in (0, 3, 5):
            state, cam = scene.frame(k, size[0] / size[1])
            mask = _body_mask(r.render(state, cam, floor=False))
            px = project(fk[k], cam.view_proj(size), size)
            # every joint centre lands on a body pixel (3 px tolerance for the sole-level toe joints)
            rows, cols = np.nonzero(mask)
            body = np.stack([cols, rows], axis=1)
            gap = np.min(np.linalg.norm(body[None, :, :] - px[:, None, :], axis=2), axis=1)
            assert gap.max() < 3.0, skeleton.names[int(np.argmax(gap))]
            # and the silhouette's extent matches the skeleton's, skull to toes, within a body's thickness
            ends = project(np.vstack([fk[k], tips[k]]), cam.view_proj(size), size)
            lo, hi = ends.min(axis=0), ends.max(axis=0)
            margin = 0.13 * (hi[1] - lo[1])
            assert cols.min() > lo[0] - margin and cols.max() < hi[0] + margin
            assert rows.min() > lo[1] - margin and rows.max() < hi[1] + margin
            assert abs(rows.min() - lo[1]) < 0.05 * (hi[1] - lo[1])   # the top of the head is at the top
    finally:
        r.release()


def test_a_frame_is_lit_and_stands_on_the_grid(ctx, skin, skeleton):
    size = (320, 240)
    scene = ClipScene(skin, Clip.rest(skeleton))
    r = Renderer(skin, size, ctx=ctx)
    try:
        state, cam = scene.frame(0, size[0] / size[1])
        img = r.render(state, cam)
        bare = r.render(ClipScene(skin, Clip.rest(skeleton), layers=("skin",)).frame(0, 4 / 3)[0], cam, floor=False)
    finally:
        r.release()
    body = _body_mask(bare)
    lum = bare[body].astype(float).mean(axis=1)
    assert lum.max() - lum.min() > 80        # shaded, not a flat silhouette
    floor = ~body
    floor[: size[1] // 2] = False            # below the horizon, around the body: grid lines vary the floor
    assert img[floor].astype(float).std() > 5
    assert np.any(np.abs(img.astype(int) - bare.astype(int)).sum(axis=2) > 30)  # overlays and floor drawn


def test_a_trajectory_running_behind_the_camera_still_draws_its_visible_part(ctx, skin, skeleton):
    from viewer.camera import OrbitCamera
    from viewer.renderer import FrameState, Lines
    cam = OrbitCamera(np.array([0.0, 0.9, 0.0]), distance=3.0, azimuth=0.0, elevation=0.0)
    # a straight path along +Z from behind the body to 2 m past the camera, split in 40 segments
    z = np.linspace(-1.0, 5.0, 41)
    path = np.stack([np.full_like(z, 0.3), np.full_like(z, 0.6), z], axis=1)
    seg = Lines(np.stack([path[:-1], path[1:]], axis=1), np.array([1.0, 0.0, 0.0, 1.0]), 3.0, on_top=True)
    r = Renderer(skin, (160, 120), ctx=ctx)
    try:
        img = r.render(FrameState(skin.matrices(skeleton, Clip.rest(skeleton).rotations)[0], None, [seg],
                                  draw_skin=False), cam, floor=False)
    finally:
        r.release()
    red = (img[..., 0] > 200) & (img[..., 1] < 80) & (img[..., 2] < 80)
    assert red.sum() > 60                       # the part in front of the camera is drawn
    rows = np.flatnonzero(red.any(axis=1))
    assert rows.max() > 100                     # reaching towards the bottom edge, where it passes the camera
