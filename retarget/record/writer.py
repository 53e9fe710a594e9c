"""The MCAP recorder: what a run read, decided and sent, on JSON channels Foxglove opens (see :mod:`.schemas`).

Times: every message's ``log_time`` is when its value was read (the recorder's ``clock``, the same monotonic clock
the hardware and the supervisor use, placed on the Unix epoch when the recording starts), its ``publish_time`` the
loop time it belongs to (s since the loop started, as ns). A late tick therefore shows as late, not on schedule.

Loss on a crash: messages go into small chunks, and a chunk is closed and handed to the operating system as soon as
``flush_interval`` has passed since the last one (checked on every message), so a ``kill -9`` loses at most the
messages of one flush interval plus the gap to the message that closes it; the file then lacks its summary and
:func:`~retarget.record.reader.read_recording` recovers every chunk before the kill.
"""
from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Callable, Iterable, Sequence

import numpy as np
from mcap.writer import CompressionType, Writer

from rig.clip import Pose
from robot.profile import Profile

from ..errors import RetargetError
from ..loop import Frame, Source
from . import schemas as S

#: seconds between flushes: the most a crash can lose (plus one message gap); 50 ms is 5 ticks at 100 Hz
FLUSH_INTERVAL = 0.05
#: bytes at which a chunk closes early, whatever the time (a cap for fast, wide recordings)
CHUNK_BYTES = 256 * 1024
#: H-Anim's +Y up onto Foxglove's +Z up: a quarter turn about +X (x, y, z, w)
_Y_UP_TO_Z_UP = {"x": float(np.sin(np.pi / 4)), "y": 0.0, "z": 0.0, "w": float(np.cos(np.pi / 4))}


class McapRecorder:
    """Records into ``path`` (.mcap). A context manager; :meth:`close` writes the summary.

    ``clock`` (s) stamps what is read; hand the run's own clock (a :class:`~retarget.loop.SimulatedClock`) to
    record a simulation. ``metadata`` goes into the file as the ``marionette`` metadata record.
    """

    def __init__(self, path: str | os.PathLike, *, clock: Callable[[], float] = time.monotonic,
                 flush_interval: float = FLUSH_INTERVAL, metadata: dict[str, str] | None = None):
        self.path = Path(path)
        if self.path.suffix.lower() != ".mcap":
            raise RetargetError(f"{self.path}: a recording must be a .mcap file")
        try:
            self._file = open(self.path, "wb")
        except OSError as e:
            raise RetargetError(f"{self.path}: cannot write: {e.strerror}") from None
        self.clock, self.flush_interval = clock, flush_interval
        self._t0, self._epoch = clock(), time.time_ns()
        self._w = Writer(self._file, chunk_size=CHUNK_BYTES, compression=CompressionType.NONE)
        self._w.start(profile="", library="marionette")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._seq: dict[int, int] = {}
        self.loop_time = 0.0            # the tick being read (set by :meth:`clocked`)
        self.closed = False
        self._w.add_metadata("marionette", {"flush_interval_s": str(flush_interval), **(metadata or {})})
        self._flushed = clock()
        self._w.flush()

    # --- time and channels ---------------------------------------------------------------------------------------
    def ns(self, t: float) -> int:
        """A clock reading (s) as the file's log time: ns since the Unix epoch."""
        return self._epoch + int(round((t - self._t0) * 1e9))

    def _channel(self, topic: str, schema: str) -> int:
        ch = self._channels.get(topic)
        if ch is None:
            if schema not in self._schemas:
                self._schemas[schema] = self._w.register_schema(schema, "jsonschema", S.schema_bytes(schema))
            ch = self._channels[topic] = self._w.register_channel(topic, "json", self._schemas[schema])
            self._seq[ch] = 0
        return ch

    def _add(self, topic: str, schema: str, payload: dict, t_read: float | None, t_loop: float | None) -> None:
        if self.closed:
            raise RetargetError(f"{self.path}: the recording is closed")
        t_read = self.clock() if t_read is None else t_read
        log = self.ns(t_read)
        payload = {"timestamp": S.stamp(log), **payload}
        ch = self._channel(topic, schema)
        pub = log if t_loop is None else max(0, int(round(t_loop * 1e9)))
        self._w.add_message(ch, log, json.dumps(payload, separators=(",", ":")).encode(), pub, self._seq[ch])
        self._seq[ch] += 1
        now = self.clock()
        if now - self._flushed >= self.flush_interval:
            self._w.flush()   # the chunk goes to the OS: a kill -9 from now on cannot lose it
            self._flushed = now

    # --- what can be recorded ------------------------------------------------------------------------------------
    def joints(self, source: str, names: Sequence[str], positions, *, t_loop: float | None = None,
               t_read: float | None = None, velocities=(), efforts=()) -> None:
        """Actuator angles as read (rad, (A,) by name) on ``/{source}/joints``."""
        self._add(S.joints_topic(source), "marionette.JointState", _joint_state(names, positions, velocities,
                                                                              efforts), t_read, t_loop)

    def goals(self, target: str, names: Sequence[str], goals, *, t_loop: float | None = None,
              t_read: float | None = None) -> None:
        """Goals as sent (rad, (A,) by name) on ``/{target}/goals``; ``t_read``: when they were sent."""
        self._add(S.goals_topic(target), "marionette.JointState", _joint_state(names, goals, (), ()), t_read, t_loop)

    def ticks(self, source: str, bus: str, names: Sequence[str], ids: Sequence[int], ticks, *,
              t_loop: float | None = None, t_read: float | None = None) -> None:
        """One bus's raw encoder ticks as read on ``/{source}/{bus}/ticks``."""
        self._add(S.ticks_topic(source, bus), "marionette.RawTicks",
                  {"bus": bus, "names": list(names), "ids": [int(i) for i in ids],
                   "ticks": [int(v) for v in np.asarray(ticks).reshape(-1)]}, t_read, t_loop)

    def pose(self, source: str, pose: Pose, *, t_loop: float | None = None, t_read: float | None = None) -> None:
        """The body's joint tree as ``foxglove.FrameTransforms`` on ``/{source}/tf``: frames ``{source}/{joint}``
        under ``{source}``, which sits in ``world`` turned from H-Anim's +Y up to Foxglove's +Z up."""
        s = pose.skeleton
        log = S.stamp(self.ns(self.clock() if t_read is None else t_read))
        frames = [f"{source}/{n}" for n in s.names]
        tf = [{"timestamp": log, "parent_frame_id": "world", "child_frame_id": source,
               "translation": {"x": 0.0, "y": 0.0, "z": 0.0}, "rotation": _Y_UP_TO_Z_UP}]
        for j, q in enumerate(np.asarray(pose.rotations, float)):
            p = s.parents[j]
            # world(j) = world(parent) @ T(offset_j) @ R_j: Foxglove's translation-then-rotation, as is
            t = pose.root_position if p < 0 else s.offsets[j]
            tf.append({"timestamp": log, "parent_frame_id": source if p < 0 else frames[p],
                       "child_frame_id": frames[j],
                       "translation": dict(zip("xyz", _short(t))),
                       "rotation": dict(zip("xyzw", _short(q[[1, 2, 3, 0]])))})
        self._add(S.tf_topic(source), "foxglove.FrameTransforms", {"transforms": tf}, t_read, t_loop)

    def event(self, kind: str, detail: str, *, t: float | None = None) -> None:
        """A supervisor event (:class:`robot.supervisor.Event`'s kind and detail; ``t`` on the recorder's clock)."""
        self._add(S.EVENTS_TOPIC, "foxglove.Log", {"level": S.LOG_LEVELS.get(kind, S.INFO),
                                                   "message": f"{kind}: {detail}", "name": "supervisor",
                                                   "file": "", "line": 0}, t, self.loop_time)

    def say(self, message: str) -> None:
        """The supervisor's ``say`` callback (``"kind: detail"``) as an event, stamped now."""
        kind, _, detail = message.partition(": ")
        self.event(kind, detail)

    def profile(self, name: str, profile: Profile) -> None:
        """Keep a profile's text in the file (metadata ``profile:{name}``), so an export needs nothing else."""
        self._w.add_metadata(f"profile:{name}", {"path": str(profile.path or ""), "name": profile.name,
                                                 "text": profile.text, "rate_hz": str(profile.rate_hz)})

    # --- attaching to a loop -------------------------------------------------------------------------------------
    def clocked(self, source: Source) -> Source:
        """``source`` that first tells the recorder which tick is being read (the ``publish_time`` of
        :meth:`reader`'s messages)."""
        def tick(t: float) -> Frame:
            self.loop_time = t
            return source(t)
        return tick

    def reader(self, source: str, hardware, profile: Profile) -> Callable[[], np.ndarray]:
        """A ``read()`` for :class:`~retarget.loop.ActuatorSource` or :class:`~retarget.drive.PuppetSource` over
        ``hardware`` (a :class:`robot.hardware.Hardware` of ``profile``): each bus's raw ticks and the angles they
        make, stamped as each bus answers, then the (A,) angles in profile order, rad."""
        bus_of = {a.name: a.bus for a in profile.actuators}
        names = [a.name for a in profile.actuators]

        def read() -> np.ndarray:
            out = np.zeros(len(names))
            for group, idx in hardware.groups:
                if hasattr(group, "read_ticks"):    # a serial bus: its registers as they came
                    raw = group.read_ticks()
                    t = self.clock()
                    out[idx] = group.table.to_radians(raw)
                    self.ticks(source, bus_of[group.names[0]], group.names, group.ids, raw, t_loop=self.loop_time,
                               t_read=t)
                else:
                    out[idx] = group.read()
            self.joints(source, names, out, t_loop=self.loop_time)
            return out
        return read

    def sink(self, source: str, names: Sequence[str] | None = None, *, kind: str = "joints",
             poses: bool = True) -> "RecordSink":
        """A loop sink recording each frame's angles by ``names`` on ``/{source}/joints`` (``kind="goals"``:
        ``/{source}/goals``; no ``names``: no angles, as when :meth:`reader` records them) and its pose on
        ``/{source}/tf``, stamped when the sink sees the frame."""
        return RecordSink(self, source, None if names is None else list(names), kind, poses)

    # --- the end -------------------------------------------------------------------------------------------------
    def close(self) -> None:
        """Writes the summary (indexes, statistics) and closes the file; twice is once."""
        if self.closed:
            return
        self.closed = True
        try:
            self._w.finish()
        finally:
            self._file.close()

    def __enter__(self) -> "McapRecorder":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class RecordSink:
    """A :class:`~retarget.loop.Sink` onto a recorder (see :meth:`McapRecorder.sink`). Stale frames (a lost reply
    repeated) are not recorded as readings: nothing new was read."""

    def __init__(self, recorder: McapRecorder, source: str, names: list[str] | None, kind: str, poses: bool):
        if kind not in ("joints", "goals"):
            raise RetargetError(f"a record sink records 'joints' or 'goals', got {kind!r}")
        self.recorder, self.source, self.names, self.kind, self.poses = recorder, source, names, kind, poses

    def __call__(self, frame: Frame) -> None:
        if frame.stale and self.kind == "joints":
            return
        r = self.recorder
        t = r.clock()
        if frame.angles is not None and self.names is not None:
            record = r.joints if self.kind == "joints" else r.goals
            record(self.source, self.names, frame.angles, t_loop=frame.t, t_read=t)
        if self.poses and frame.pose is not None:
            r.pose(self.source, frame.pose, t_loop=frame.t, t_read=t)


def _joint_state(names: Iterable[str], positions, velocities, efforts) -> dict:
    names = list(names)
    p = np.asarray(positions, float).reshape(-1)
    if len(p) != len(names):
        raise RetargetError(f"{len(p)} values for {len(names)} actuators")
    return {"names": names, "positions": _numbers(p), "velocities": _numbers(velocities), "efforts": _numbers(efforts)}


def _short(values) -> list[float]:
    """Poses to 1e-7 (0.1 um, 0.1 urad): a body's transforms are most of a file's bytes, and the panel needs less."""
    return [round(float(x), 7) for x in values]


def _numbers(values) -> list:
    """Floats for JSON, which has no NaN: a value not known (a lost reply) is null."""
    return [float(x) if np.isfinite(x) else None for x in np.asarray(values, float).reshape(-1)]
