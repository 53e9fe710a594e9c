"""Reading a recording back: joint angles, goals and raw ticks per actuator name, with their times.

A file whose writer was killed has no summary; its chunks are read in order up to the first incomplete record,
and :attr:`Recording.complete` says so. Every problem is one :class:`~retarget.errors.RetargetError` line naming
the file.
"""
from __future__ import annotations

import json
import os
import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.exceptions import EndOfFile, InvalidMagic, McapError
from mcap.records import Channel, Footer, Message, Metadata
from mcap.stream_reader import StreamReader

from ..errors import RetargetError
from . import schemas as S

MAGIC = b"\x89MCAP0\r\n"


@dataclass
class Track:
    """One channel's values in time.

    names   (A,) actuator names
    t       (T,) s, when each value was read, from the recording's first message
    t_loop  (T,) s, the loop time each value belongs to
    values  (T, A): rad for joints and goals, raw ticks for a bus (NaN where a value was not known)
    """

    topic: str
    names: list[str]
    t: np.ndarray
    t_loop: np.ndarray
    values: np.ndarray

    def even(self, rate: float) -> np.ndarray:
        """The values on an even grid of read times at ``rate`` Hz from the first reading, (F, A) (linear between
        readings; a lost reading is left out)."""
        ok = np.all(np.isfinite(self.values), axis=1)
        t, v = self.t[ok], self.values[ok]
        if not len(t):
            raise RetargetError(f"{self.topic}: no complete reading to resample")
        grid = t[0] + np.arange(int(np.floor((t[-1] - t[0]) * rate + 1e-9)) + 1) / rate
        return np.stack([np.interp(grid, t, v[:, k]) for k in range(v.shape[1])], axis=1)


@dataclass
class Recording:
    path: Path
    complete: bool                      # False: the writer did not finish (killed); what was flushed is here
    tracks: dict[str, Track]            # by topic
    events: list[dict] = field(default_factory=list)     # {"t", "kind", "detail"}, t as in Track.t
    metadata: dict[str, dict] = field(default_factory=dict)
    start_ns: int = 0                   # log time of the first message, ns since the Unix epoch
    topics: dict[str, int] = field(default_factory=dict)  # every channel with messages: how many

    def _track(self, topic: str, what: str) -> Track:
        if topic not in self.tracks:
            have = ", ".join(sorted(self.tracks)) or "none"
            raise RetargetError(f"{self.path}: no {what} channel {topic} (it has: {have})")
        return self.tracks[topic]

    def joints(self, source: str) -> Track:
        return self._track(S.joints_topic(source), "joint")

    def goals(self, target: str) -> Track:
        return self._track(S.goals_topic(target), "goal")

    def ticks(self, source: str, bus: str) -> Track:
        return self._track(S.ticks_topic(source, bus), "tick")

    @property
    def sources(self) -> list[str]:
        """Names with a joints channel (``/{name}/joints``), in the order they were first recorded."""
        return [tr.topic.split("/")[1] for tr in self.tracks.values() if tr.topic.endswith("/joints")]


def read_recording(path: str | os.PathLike) -> Recording:
    """Read a recording (complete, or cut short by a crash) into per-channel tracks."""
    path = Path(path)
    try:
        f = open(path, "rb")
    except FileNotFoundError:
        raise RetargetError(f"{path}: no such recording") from None
    except OSError as e:
        raise RetargetError(f"{path}: cannot read: {e.strerror}") from None
    channels: dict[int, Channel] = {}
    rows: dict[int, list] = {}
    metadata: dict[str, dict] = {}
    complete, seen = False, 0
    with f:
        head = f.read(len(MAGIC))
        if not head:
            raise RetargetError(f"{path}: an empty file, not a recording")
        if not MAGIC.startswith(head):
            raise RetargetError(f"{path}: not an MCAP file")
        f.seek(0)
        try:
            for record in StreamReader(f, record_size_limit=1 << 30).records:
                seen += 1
                if isinstance(record, Channel):
                    channels[record.id] = record
                    rows.setdefault(record.id, [])
                elif isinstance(record, Message):
                    if record.channel_id in rows:
                        rows[record.channel_id].append(record)
                elif isinstance(record, Metadata):
                    metadata[record.name] = dict(record.metadata)
                elif isinstance(record, Footer):
                    complete = True
        except InvalidMagic:
            raise RetargetError(f"{path}: not an MCAP file") from None
        except (EndOfFile, struct.error):     # a record (or the magic) cut short: the file ends mid-write
            if not seen:
                raise RetargetError(f"{path}: truncated before its first record (an empty or cut-off file)") from None
        except McapError as e:   # a damaged record: what came before it stands
            if not seen:
                raise RetargetError(f"{path}: not a readable MCAP file ({e})") from None
    return _assemble(path, complete, channels, rows, metadata)


def _assemble(path, complete, channels, rows, metadata) -> Recording:
    firsts = [m.log_time for ms in rows.values() for m in ms[:1]]
    start = min(firsts) if firsts else 0
    tracks: dict[str, Track] = {}
    events: list[dict] = []
    for cid, msgs in rows.items():
        topic = channels[cid].topic
        if not msgs:
            continue
        try:
            data = [json.loads(m.data) for m in msgs]
        except ValueError:
            raise RetargetError(f"{path}: channel {topic} holds a message that is not JSON") from None
        t = (np.array([m.log_time for m in msgs], np.int64) - start) / 1e9
        if topic == S.EVENTS_TOPIC:
            for ti, d in zip(t, data):
                kind, _, detail = d.get("message", "").partition(": ")
                events.append({"t": float(ti), "kind": kind, "detail": detail})
            continue
        key = "ticks" if topic.endswith("/ticks") else "positions" if "positions" in data[0] else None
        if key is None:
            continue    # a pose channel (foxglove.FrameTransforms): for Foxglove, not for replay
        names = data[0]["names"]
        if any(d["names"] != names for d in data):
            raise RetargetError(f"{path}: channel {topic} changes its actuator names mid-recording")
        values = np.array([[np.nan if v is None else v for v in d[key]] for d in data], float)
        t_loop = np.array([m.publish_time for m in msgs], np.int64) / 1e9
        tracks[topic] = Track(topic, names, t, t_loop, values)
    events.sort(key=lambda e: e["t"])
    topics = {channels[cid].topic: len(msgs) for cid, msgs in rows.items() if msgs}
    return Recording(path, complete, tracks, events, metadata, start, topics)
