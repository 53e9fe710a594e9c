"""Live frames: the interface the realtime loop hands the preview its poses through, and a generated motion
that demonstrates it.

A frame source is any iterable of :class:`LiveFrame` (or of ``(rotations, root_position)`` pairs), or a callable
returning the latest frame (or None while nothing new has arrived). The preview never reaches into the loop that
produces the frames: the loop pushes, the preview pulls the newest one per displayed frame.
"""
from __future__ import annotations

import collections
import threading
import time
from dataclasses import dataclass
from typing import Iterable, Iterator

import numpy as np

from rig.rotation import quat_from_euler

from .errors import ViewerError


@dataclass
class LiveFrame:
    """One pose of the driving skeleton: rotations (J, 4) local quaternions (w, x, y, z), root_position (3,) m,
    time (s) when it was produced."""

    rotations: np.ndarray
    root_position: np.ndarray
    time: float = 0.0


def _as_frame(item, k: int, rate: float) -> LiveFrame:
    if isinstance(item, LiveFrame):
        return item
    try:
        rot, root = item
    except (TypeError, ValueError):
        raise ViewerError("a live frame must be a LiveFrame or a (rotations, root_position) pair") from None
    return LiveFrame(np.asarray(rot, float), np.asarray(root, float), k / rate)


def frames(source, rate: float = 30.0) -> Iterator[LiveFrame | None]:
    """Normalise a frame source into an iterator of LiveFrame (None: no new frame yet, keep the last)."""
    if callable(source):
        k = 0
        while True:
            item = source()
            yield None if item is None else _as_frame(item, k, rate)
            k += 1
    elif isinstance(source, Iterable):
        for k, item in enumerate(source):
            yield _as_frame(item, k, rate)
    else:
        raise ViewerError(f"not a frame source: {type(source).__name__} (give an iterable or a callable)")


class FrameBox:
    """A thread-safe mailbox a producer (the realtime loop) pushes frames into and the window pulls from.
    Call it to get the newest frame since the last call (None if there is none): it is a frame source."""

    def __init__(self, keep: int = 1):
        self._q = collections.deque(maxlen=keep)
        self._lock = threading.Lock()

    def push(self, rotations, root_position, time: float = 0.0) -> None:
        with self._lock:
            self._q.append(LiveFrame(np.asarray(rotations, float), np.asarray(root_position, float), time))

    def __call__(self) -> LiveFrame | None:
        with self._lock:
            return self._q.pop() if self._q else None

    def sink(self, frame) -> None:
        """A sink for the realtime loop: takes any frame with ``.pose`` (rotations, root_position) and ``.t``."""
        pose = frame.pose
        if pose is not None:
            self.push(pose.rotations, pose.root_position, float(getattr(frame, "t", 0.0)))


def demo_pose(skeleton, t: float):
    """The generated motion at time ``t`` (s): walking in place with swinging arms and an elbow that curls (so
    the biceps bulges). Returns rotations (J, 4) and root position (3,). Joints the skeleton lacks are skipped."""
    names = set(skeleton.names)
    ph = 2 * np.pi * t / 1.2
    e = np.zeros((len(skeleton), 3))

    def put(name, axis, value):
        if name in names:
            e[skeleton.index(name), axis] = value

    put("l_hip", 0, -0.45 * np.sin(ph))
    put("r_hip", 0, 0.45 * np.sin(ph))
    put("l_knee", 0, 0.7 * max(0.0, np.sin(ph + 1.2)))
    put("r_knee", 0, 0.7 * max(0.0, -np.sin(ph + 1.2)))
    put("l_shoulder", 0, 0.4 * np.sin(ph))
    put("r_shoulder", 0, -0.4 * np.sin(ph))
    put("l_elbow", 0, -0.3 - 0.9 * (0.5 + 0.5 * np.sin(ph)))
    put("r_elbow", 0, -0.3 - 0.9 * (0.5 - 0.5 * np.sin(ph)))
    put("vl5", 1, 0.15 * np.sin(ph))
    root = skeleton.centers[0] + np.array([0.0, 0.015 * np.cos(2 * ph), 0.0])
    return quat_from_euler(e, "XYZ"), root


def demo_motion(skeleton, rate: float = 30.0, seconds: float | None = None,
                realtime: bool = False) -> Iterator[LiveFrame]:
    """:func:`demo_pose` as a frame source: endless unless ``seconds`` is given; ``realtime`` stamps each frame
    with the wall clock instead of k / rate, like a live loop would."""
    k = 0
    start = time.perf_counter()
    while seconds is None or k < seconds * rate:
        t = time.perf_counter() - start if realtime else k / rate
        rot, root = demo_pose(skeleton, t)
        yield LiveFrame(rot, root, t)
        k += 1
