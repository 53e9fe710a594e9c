"""What a recording's channels carry: topic names and the JSON schemas Foxglove opens them with.

Every channel is JSON-encoded (``message_encoding = "json"``, ``schema encoding = "jsonschema"``).

| topic | schema | one message |
|---|---|---|
| ``/{source}/joints`` | ``marionette.JointState`` | actuator angles as read, rad, by actuator name |
| ``/{target}/goals`` | ``marionette.JointState`` | goals as sent, rad, by actuator name |
| ``/{source}/{bus}/ticks`` | ``marionette.RawTicks`` | one bus's raw encoder ticks as read, by actuator name and ID |
| ``/{source}/tf`` | ``foxglove.FrameTransforms`` | the body's joint tree: the 3D panel plays it |
| ``/supervisor/events`` | ``foxglove.Log`` | a supervisor event, ``"kind: detail"`` (the Log panel lists them) |

``marionette.JointState`` has the fields of ROS's sensor_msgs/JointState (``names``, ``positions``,
``velocities``, ``efforts``; an empty list where a quantity was not measured, since JSON has no NaN).
"""
from __future__ import annotations

import json

_TIME = {"type": "object", "title": "time", "properties": {"sec": {"type": "integer", "minimum": 0},
                                                          "nsec": {"type": "integer", "minimum": 0,
                                                                   "maximum": 999999999}}}
_NUMBERS = {"type": "array", "items": {"type": "number"}}
_STRINGS = {"type": "array", "items": {"type": "string"}}


def _xyz(*keys: str, title: str) -> dict:
    return {"type": "object", "title": title, "properties": {k: {"type": "number"} for k in keys},
            "required": list(keys)}


JOINT_STATE = {
    "title": "marionette.JointState", "type": "object",
    "description": "Actuator angles (rad), velocities (rad/s) and efforts (N*m) by actuator name",
    "properties": {"timestamp": _TIME, "names": _STRINGS, "positions": _NUMBERS, "velocities": _NUMBERS,
                   "efforts": _NUMBERS},
    "required": ["timestamp", "names", "positions"],
}

RAW_TICKS = {
    "title": "marionette.RawTicks", "type": "object",
    "description": "One bus's Present_Position registers as read, raw encoder ticks",
    "properties": {"timestamp": _TIME, "bus": {"type": "string"}, "names": _STRINGS,
                   "ids": {"type": "array", "items": {"type": "integer"}}, "ticks": {"type": "array",
                                                                                     "items": {"type": "integer"}}},
    "required": ["timestamp", "bus", "names", "ticks"],
}

# Foxglove's own schemas (foxglove/foxglove-sdk schemas/jsonschema), the fields this recorder writes
FRAME_TRANSFORMS = {
    "title": "foxglove.FrameTransforms", "type": "object", "description": "An array of FrameTransform messages",
    "properties": {"transforms": {"type": "array", "items": {
        "title": "foxglove.FrameTransform", "type": "object",
        "properties": {"timestamp": _TIME, "parent_frame_id": {"type": "string"}, "child_frame_id": {"type": "string"},
                       "translation": _xyz("x", "y", "z", title="foxglove.Vector3"),
                       "rotation": _xyz("x", "y", "z", "w", title="foxglove.Quaternion")},
        "required": ["timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"]}}},
    "required": ["transforms"],
}

LOG = {
    "title": "foxglove.Log", "type": "object", "description": "A log message",
    "properties": {"timestamp": _TIME, "level": {"type": "integer", "minimum": 0, "maximum": 5},
                   "message": {"type": "string"}, "name": {"type": "string"}, "file": {"type": "string"},
                   "line": {"type": "integer", "minimum": 0}},
    "required": ["timestamp", "level", "message", "name", "file", "line"],
}

SCHEMAS = {s["title"]: s for s in (JOINT_STATE, RAW_TICKS, FRAME_TRANSFORMS, LOG)}

#: foxglove.LogLevel for each supervisor event kind (INFO otherwise)
LOG_LEVELS = {"hold": 3, "derate": 3, "reenable": 3, "safe state": 3, "stop": 4}
INFO = 2


def schema_bytes(title: str) -> bytes:
    return json.dumps(SCHEMAS[title], separators=(",", ":")).encode()


def joints_topic(source: str) -> str:
    return f"/{source}/joints"


def goals_topic(target: str) -> str:
    return f"/{target}/goals"


def ticks_topic(source: str, bus: str) -> str:
    return f"/{source}/{bus}/ticks"


def tf_topic(source: str) -> str:
    return f"/{source}/tf"


EVENTS_TOPIC = "/supervisor/events"


def stamp(ns: int) -> dict:
    """A foxglove ``time`` from nanoseconds."""
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}
