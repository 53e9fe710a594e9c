"""The MCAP recorder and reader: times as read, Foxglove's schemas, a body the 3D panel can play, bad files."""
import json

import numpy as np
import pytest
from mcap.reader import make_reader

from retarget import RetargetError
from retarget.loop import ClipSource, Loop, SimulatedClock
from retarget.record import McapRecorder, read_recording
from rig import Clip, Pose, humanoid
from rig.rotation import quat_from_axis_angle, quat_rotate

NAMES = ["shoulder", "elbow"]


def _record(path, clock, ticks=20, lag=0.003):
    """Readings that come ``lag`` s after each nominal 10 ms tick; goals sent 1 ms after that."""
    t0 = clock()
    with McapRecorder(path, clock=clock) as rec:
        for k in range(ticks):
            clock.sleep(t0 + 0.01 * k + lag - clock())
            a = [0.1 * k, -0.05 * k]
            rec.ticks("arm", "bus0", NAMES, [1, 2], [2048 + k, 2048 - k], t_loop=0.01 * k)
            rec.joints("arm", NAMES, a, t_loop=0.01 * k)
            clock.sleep(0.001)
            rec.goals("robot", NAMES, a, t_loop=0.01 * k)
            if k == 5:
                rec.say("hold: no fresh goal for 60 ms: holding the last one")
    return rec


def test_values_come_back_by_name_stamped_when_read_not_when_due(tmp_path):
    clock = SimulatedClock(100.0)
    _record(tmp_path / "r.mcap", clock)
    r = read_recording(tmp_path / "r.mcap")
    assert r.complete and r.sources == ["arm"]
    j, g, raw = r.joints("arm"), r.goals("robot"), r.ticks("arm", "bus0")
    assert j.names == NAMES and j.values.shape == (20, 2)
    np.testing.assert_allclose(j.values[:, 1], -0.05 * np.arange(20))
    np.testing.assert_allclose(j.t_loop, 0.01 * np.arange(20), atol=1e-9)          # publish time: the loop's tick
    np.testing.assert_allclose(j.t, 0.01 * np.arange(20), atol=1e-9)                # from the first reading
    np.testing.assert_allclose(g.t - j.t, 0.001, atol=1e-9)                         # log time: when it happened
    np.testing.assert_array_equal(raw.values[:, 0], 2048 + np.arange(20))
    assert r.events == [{"t": pytest.approx(0.051), "kind": "hold", "detail": "no fresh goal for 60 ms: holding "
                                                                              "the last one"}]


def test_channels_are_json_with_foxglove_schemas(tmp_path):
    clock = SimulatedClock()
    s = humanoid(1)
    with McapRecorder(tmp_path / "r.mcap", clock=clock) as rec:
        rec.pose("puppet", Pose.rest(s), t_loop=0.0)
        rec.joints("puppet", NAMES, [0.0, 0.0])
        rec.event("stop", "stale input: no fresh goal")
    with open(tmp_path / "r.mcap", "rb") as f:
        messages = list(make_reader(f).iter_messages())
    seen = {c.topic: (s_.name, s_.encoding, c.message_encoding) for s_, c, _ in messages}
    for s_, _, m in messages:    # every field the schema requires is there, the schema's own and its items'
        schema, data = json.loads(s_.data), json.loads(m.data)
        assert set(schema["required"]) <= set(data)
        for key, prop in schema["properties"].items():
            if prop.get("type") == "array" and "required" in prop["items"]:
                assert all(set(prop["items"]["required"]) <= set(item) for item in data[key])
    assert seen == {"/puppet/tf": ("foxglove.FrameTransforms", "jsonschema", "json"),
                    "/puppet/joints": ("marionette.JointState", "jsonschema", "json"),
                    "/supervisor/events": ("foxglove.Log", "jsonschema", "json")}


def _transforms(path):
    with open(path, "rb") as f:
        return [json.loads(m.data)["transforms"] for _, _, m in make_reader(f).iter_messages(topics=["/body/tf"])]


def test_the_frame_tree_composes_to_the_bodys_joint_positions_with_z_up(tmp_path):
    s = humanoid(1)
    rng = np.random.default_rng(0)
    pose = Pose(s, quat_from_axis_angle(rng.normal(size=(len(s), 3)), rng.uniform(-1, 1, len(s))),
                np.array([0.1, 0.9, -0.2]))
    with McapRecorder(tmp_path / "r.mcap", clock=SimulatedClock()) as rec:
        rec.pose("body", pose)
    (tf,) = _transforms(tmp_path / "r.mcap")
    assert {t["child_frame_id"] for t in tf} == {"body", *(f"body/{n}" for n in s.names)}
    by_child = {t["child_frame_id"]: t for t in tf}
    world = {"world": (np.array([1.0, 0, 0, 0]), np.zeros(3))}

    def place(frame):   # (rotation (w, x, y, z), origin) of a frame in "world"
        if frame not in world:
            t = by_child[frame]
            q_p, o_p = place(t["parent_frame_id"])
            r, v = t["rotation"], t["translation"]
            q = np.array([r["w"], r["x"], r["y"], r["z"]])
            from rig.rotation import quat_mul
            world[frame] = (quat_mul(q_p, q), o_p + quat_rotate(q_p, [v["x"], v["y"], v["z"]]))
        return world[frame]

    got = np.array([place(f"body/{n}")[1] for n in s.names])
    up = pose.positions()                                   # H-Anim: +Y up; Foxglove: +Z up, so (x, y, z) -> (x, -z, y)
    np.testing.assert_allclose(got, np.stack([up[:, 0], -up[:, 2], up[:, 1]], axis=1), atol=1e-6)


def test_a_loop_sink_records_what_each_frame_carries(tmp_path):
    s = humanoid(1)
    clip = Clip.rest(s, 11, rate=100)
    clock = SimulatedClock()
    with McapRecorder(tmp_path / "r.mcap", clock=clock) as rec:
        Loop(ClipSource(clip), sinks=[rec.sink("body")], rate_hz=100, clock=clock, sleep=clock.sleep).run(0.1)
    r = read_recording(tmp_path / "r.mcap")
    assert r.topics == {"/body/tf": 10} and r.sources == []


def test_a_file_cut_short_reads_up_to_the_cut(tmp_path):
    clock = SimulatedClock()
    _record(tmp_path / "r.mcap", clock, ticks=200)
    data = (tmp_path / "r.mcap").read_bytes()
    (tmp_path / "cut.mcap").write_bytes(data[: len(data) // 2])
    whole, cut = read_recording(tmp_path / "r.mcap"), read_recording(tmp_path / "cut.mcap")
    assert not cut.complete
    n = len(cut.joints("arm").t)
    assert 0 < n < 200
    np.testing.assert_array_equal(cut.joints("arm").values, whole.joints("arm").values[:n])


def test_bad_files_are_one_line_errors(tmp_path):
    (tmp_path / "text.mcap").write_text("not a recording\n")
    with pytest.raises(RetargetError, match="not an MCAP file"):
        read_recording(tmp_path / "text.mcap")
    _record(tmp_path / "r.mcap", SimulatedClock())
    (tmp_path / "short.mcap").write_bytes((tmp_path / "r.mcap").read_bytes()[:5])
    with pytest.raises(RetargetError, match="truncated before its first record"):
        read_recording(tmp_path / "short.mcap")
    with pytest.raises(RetargetError, match=r"no joint channel /robot/joints \(it has: /arm/bus0/ticks, /arm/joints"):
        read_recording(tmp_path / "r.mcap").joints("robot")
    with pytest.raises(RetargetError, match="no such recording"):
        read_recording(tmp_path / "absent.mcap")
    with pytest.raises(RetargetError, match="must be a .mcap file"):
        McapRecorder(tmp_path / "r.bag")
    for e in (RetargetError,):
        assert "\n" not in str(e("x"))
