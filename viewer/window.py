"""The interactive preview: a moderngl-window window with an orbit camera and play/pause, for a clip or for live
frames. The body is drawn by the same offscreen :class:`Renderer` and copied to the window, so what the window
shows is what `marionette render` writes. Without a display, :func:`has_display` says so and callers write files.

Controls: drag to orbit, wheel to zoom, space play/pause, left/right step a frame (paused), S saves a PNG, Esc quits.
"""
from __future__ import annotations

import logging
import os
import time

import numpy as np

from .errors import ViewerError
from .renderer import Renderer
from .scene import ClipScene, LiveScene


def has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class Player:
    """Playback state independent of any window: the frame to show at a wall-clock time, play/pause and
    stepping, and the camera the user has orbited. ``scene`` is a ClipScene or a LiveScene with a ``source``."""

    def __init__(self, scene, size, source=None):
        self.scene, self.size, self.source = scene, size, source
        self.playing = True
        self.index = 0
        self.clock = 0.0
        self.view = {"azimuth": np.radians(30), "elevation": np.radians(12), "zoom": 1.0}

    def toggle(self) -> None:
        self.playing = not self.playing

    def step(self, k: int) -> None:
        if isinstance(self.scene, ClipScene):
            self.playing = False
            self.index = (self.index + k) % len(self.scene)

    def advance(self, dt: float) -> None:
        if self.playing and isinstance(self.scene, ClipScene):
            self.clock += dt
            self.index = int(self.clock * self.scene.rate) % len(self.scene)

    def orbit(self, dx: float, dy: float) -> None:
        self.view["azimuth"] -= dx * 0.01
        self.view["elevation"] = float(np.clip(self.view["elevation"] + dy * 0.01, -1.3, 1.45))

    def zoom(self, wheel: float) -> None:
        self.view["zoom"] = float(np.clip(self.view["zoom"] * 0.9 ** wheel, 0.2, 8.0))

    def current(self):
        """(FrameState, camera) to draw now."""
        aspect = self.size[0] / self.size[1]
        if isinstance(self.scene, ClipScene):
            state, cam = self.scene.frame(self.index, aspect)
        else:
            frame = next(self.source, None) if self.playing else None
            state, cam = self.scene.frame(frame, aspect)
        cam.azimuth, cam.elevation = self.view["azimuth"], self.view["elevation"]
        cam.distance *= self.view["zoom"]
        return state, cam


def run_window(skin, skeleton, clip=None, source=None, size=(960, 720), method="lbs", window: str | None = None,
               max_frames: int | None = None, snapshot=None):
    """Open the preview window (blocks until closed) and return how many frames it drew. ``window`` picks a
    moderngl-window backend ("pyglet", "headless"...); ``max_frames`` stops after that many frames;
    ``snapshot`` (a .png path) saves what the window showed last."""
    try:
        import moderngl_window as mglw
        from moderngl_window.context.base import WindowConfig
    except ImportError as e:  # pragma: no cover - a dependency of the package
        raise ViewerError(f"moderngl-window is not installed ({e})") from None
    if clip is None and source is None:
        raise ViewerError("the preview needs a clip or a live frame source")
    from .live import frames
    scene = ClipScene(skin, clip) if clip is not None else LiveScene(skin, skeleton)
    player = Player(scene, size, None if clip is not None else frames(source))

    class Preview(WindowConfig):
        gl_version = (3, 3)
        log_level = logging.WARNING  # moderngl-window's INFO lines would bury the CLI's own messages
        title = "marionette preview"
        window_size = size
        aspect_ratio = None
        resizable = False
        vsync = True

        def __init__(self, **kw):
            super().__init__(**kw)
            self.renderer = Renderer(skin, size, method=method, ctx=self.ctx)
            self.frames = 0
            self.last = time.perf_counter()

        def on_render(self, t: float, dt: float):
            player.advance(dt)
            state, cam = player.current()
            self.renderer.render(state, cam, read=False)
            self.ctx.copy_framebuffer(self.wnd.fbo, self.renderer.frame_buffer)
            self.frames += 1
            if max_frames is not None and self.frames >= max_frames:
                self.save()
                self.wnd.close()

        def save(self):
            if snapshot is not None:
                import imageio.v2 as imageio
                w, h = self.wnd.fbo.size
                img = np.frombuffer(self.wnd.fbo.read(components=3), np.uint8).reshape(h, w, 3)[::-1]
                imageio.imwrite(snapshot, img)

        def on_key_event(self, key, action, modifiers):
            keys = self.wnd.keys
            if action != keys.ACTION_PRESS:
                return
            if key == keys.SPACE:
                player.toggle()
            elif key == keys.RIGHT:
                player.step(1)
            elif key == keys.LEFT:
                player.step(-1)
            elif key == keys.S:
                import imageio.v2 as imageio
                state, cam = player.current()
                imageio.imwrite("preview_snapshot.png", self.renderer.render(state, cam))
            elif key == keys.ESCAPE:
                self.save()
                self.wnd.close()

        def on_mouse_drag_event(self, x, y, dx, dy):
            player.orbit(dx, dy)

        def on_mouse_scroll_event(self, x_offset, y_offset):
            player.zoom(y_offset)

    args = ["--window", window or ("headless" if not has_display() else "pyglet"), "--size", f"{size[0]}x{size[1]}"]
    if (window or "") == "headless" or not has_display():
        args += ["--backend", "egl"]
    try:
        config = mglw.create_window_config_instance(Preview, args=args)
    except Exception as e:
        raise ViewerError(f"cannot open the preview window ({type(e).__name__}: {e})") from None
    mglw.run_window_config_instance(config)
    return config.frames
