"""Recording: a run's readings, goals, raw ticks, body poses and supervisor events into MCAP, and back.

    from retarget.record import McapRecorder, read_recording

    with McapRecorder("run.mcap") as rec:
        read = rec.reader("puppet", arm, puppet)           # raw ticks and angles per bus, stamped when read
        Loop(rec.clocked(ActuatorSource(read, puppet)), sinks=[rec.sink("puppet")]).run(5.0)
    rec_ = read_recording("run.mcap")                      # also a file cut short by a kill -9
    rec_.joints("puppet").even(100.0)                      # (F, A) rad on an even grid

Channels and schemas: :mod:`retarget.record.schemas`.
"""
from .reader import Recording, Track, read_recording
from .writer import FLUSH_INTERVAL, McapRecorder, RecordSink

__all__ = ["FLUSH_INTERVAL", "McapRecorder", "RecordSink", "Recording", "Track", "read_recording"]
