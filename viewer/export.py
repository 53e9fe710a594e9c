"""Writing frames: PNG (one file, or one per frame numbered after the clip's frame), GIF (pillow) and MP4 (the
ffmpeg binary inside imageio-ffmpeg, H.264)."""
from __future__ import annotations

import os
from pathlib import Path

import imageio.v2 as imageio
import numpy as np

from .errors import ViewerError

FORMATS = (".png", ".gif", ".mp4")


def output_kind(path) -> str:
    ext = Path(path).suffix.lower()
    if ext not in FORMATS:
        raise ViewerError(f"{path}: unknown output type {ext or '(none)'!r}; use .png, .gif or .mp4")
    return ext[1:]


class FrameWriter:
    """Context manager taking (h, w, 3) uint8 frames one at a time. ``fps`` frames per second; ``numbers``
    names PNG files when more than one frame is written (frame.png -> frame_0012.png)."""

    def __init__(self, path, fps: float, count: int, numbers=None):
        self.path, self.kind, self.fps, self.count = Path(path), output_kind(path), float(fps), count
        self.numbers = list(numbers) if numbers is not None else list(range(count))
        self.written: list[Path] = []
        self._writer = None
        self._i = 0
        parent = self.path.parent
        if not parent.exists():
            raise ViewerError(f"{path}: folder {parent} does not exist")

    def __enter__(self):
        if self.kind == "gif":
            # GIF frame times are in hundredths of a second: keep the clip's rate as close as that allows
            self._writer = imageio.get_writer(self.path, mode="I", duration=1000.0 / self.fps, loop=0)
        elif self.kind == "mp4":
            self._writer = imageio.get_writer(self.path, fps=self.fps, codec="libx264", quality=7,
                                              pixelformat="yuv420p", macro_block_size=2)
        return self

    def write(self, image: np.ndarray) -> None:
        img = np.asarray(image, np.uint8)
        if self.kind == "png":
            if self.count == 1:
                target = self.path
            else:
                target = self.path.with_name(f"{self.path.stem}_{self.numbers[self._i]:04d}{self.path.suffix}")
            imageio.imwrite(target, img)
            self.written.append(target)
        else:
            if self.kind == "mp4" and (img.shape[0] % 2 or img.shape[1] % 2):
                img = np.pad(img, ((0, img.shape[0] % 2), (0, img.shape[1] % 2), (0, 0)), mode="edge")
            self._writer.append_data(img)
        self._i += 1

    def __exit__(self, *exc):
        if self._writer is not None:
            self._writer.close()
            self.written.append(self.path)
        if exc[0] is not None and self.kind != "png" and self.path.exists():
            os.unlink(self.path)  # no half-written movie left behind
        return False
