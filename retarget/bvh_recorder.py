"""A BVH recording written as the run goes: a kill loses at most the last ``flush_s`` of motion, and the file on
disk is a complete, readable BVH at every flush (its frame count is rewritten in place each time).

A loop sink: ``BvhRecorder(path, skeleton, rate)`` takes each :class:`~retarget.loop.Frame`'s pose; ``close()``
(or leaving it as a context manager) writes what is left. The frame count sits in a fixed-width field, so
rewriting it never moves the motion rows after it.
"""
from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Callable

import numpy as np

from rig.bvh import format_bvh
from rig.clip import Clip, Pose
from rig.skeleton import Skeleton

from .errors import RetargetError

_COUNT_WIDTH = 12   # digits the frame count may grow to without moving the rows after it


class BvhRecorder:
    def __init__(self, path: str | os.PathLike, skeleton: Skeleton, rate: float, *, flush_s: float = 0.1,
                 clock: Callable[[], float] = time.monotonic):
        self.path, self.skeleton, self.rate, self.flush_s, self.clock = Path(path), skeleton, float(rate), flush_s, clock
        self.rotations: list[np.ndarray] = []
        self.roots: list[np.ndarray] = []
        self.frames = 0
        self._file = None
        self._count_at = 0
        self._last_flush = clock()
        try:
            self._file = open(self.path, "w", encoding="utf-8")
        except OSError as e:
            raise RetargetError(f"cannot write the recording {self.path}: {e.strerror}") from None

    def __call__(self, frame) -> None:
        pose: Pose | None = frame.pose
        if pose is None:
            return
        self.rotations.append(np.asarray(pose.rotations, float))
        self.roots.append(np.asarray(pose.root_position, float))
        if self.clock() - self._last_flush >= self.flush_s:
            self.flush()

    def _rows(self, clip: Clip) -> tuple[str, str]:
        text = format_bvh(clip)
        head, _, rest = text.partition("MOTION\n")
        rows = rest.split("\n", 2)[2]      # after "Frames: n" and "Frame Time: t"
        return head, rows

    def flush(self) -> None:
        """Append the frames taken since the last flush and rewrite the frame count; the file is then whole."""
        self._last_flush = self.clock()
        if self._file is None or not self.rotations:
            return
        clip = Clip(self.skeleton, np.stack(self.rotations), np.stack(self.roots), self.rate)
        head, rows = self._rows(clip)
        f = self._file
        if self.frames == 0:
            f.write(head + "MOTION\nFrames: ")
            self._count_at = f.tell()
            f.write(" " * _COUNT_WIDTH + f"\nFrame Time: {1.0 / self.rate:.9g}\n")
        f.write(rows)
        self.frames += clip.frames
        self.rotations.clear()
        self.roots.clear()
        end = f.tell()
        f.seek(self._count_at)
        f.write(f"{self.frames:<{_COUNT_WIDTH}d}")
        f.seek(end)
        f.flush()       # in the operating system's hands: a killed process loses nothing written up to here

    def close(self) -> int:
        """Write what is left and close; returns the frames written."""
        if self._file is not None:
            try:
                self.flush()
            finally:
                self._file.close()
                self._file = None
        return self.frames

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
