"""A BVH recording on disk is whole at every flush and never more than one flush interval behind the run."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from retarget.bvh_recorder import BvhRecorder
from retarget.loop import Frame
from rig import Pose, humanoid
from rig.bvh import read_bvh

ROOT = Path(__file__).resolve().parents[2]


def test_the_file_is_readable_and_at_most_one_flush_behind_at_every_moment(tmp_path):
    skel = humanoid(1, 0.5)
    t = [0.0]
    path = tmp_path / "rec.bvh"
    rec = BvhRecorder(path, skel, 100.0, flush_s=0.1, clock=lambda: t[0])
    rng = np.random.default_rng(0)
    for k in range(1, 251):
        t[0] = k / 100.0
        q = rng.normal(size=(len(skel), 4))
        rec(Frame(t[0], Pose(skel, q / np.linalg.norm(q, axis=1, keepdims=True), skel.centers[0] + [0, 0, k * 1e-3])))
        if k % 37 == 0 or k == 250:                     # a kill could come at any of these moments
            on_disk = read_bvh(path) if path.stat().st_size else None
            kept = on_disk.frames if on_disk is not None else 0
            assert k - kept <= 10, (k, kept)            # 100 ms at 100 Hz
    assert rec.close() == 250
    clip = read_bvh(path)
    assert clip.frames == 250 and np.isclose(clip.rate, 100.0)
    assert np.isclose(clip.root_position[-1, 2], skel.centers[0, 2] + 0.25, atol=1e-6)


def test_a_killed_puppet_run_leaves_a_readable_recording(tmp_path):
    out = tmp_path / "cap.bvh"
    p = subprocess.Popen([sys.executable, "-m", "marionette", "puppet", "--duration", "60", "--record", str(out)],
                         cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                         env=dict(os.environ, PYTHONUNBUFFERED="1"))
    try:
        end = time.monotonic() + 60
        while time.monotonic() < end and not (out.exists() and out.stat().st_size > 2000) and p.poll() is None:
            time.sleep(0.05)
        assert p.poll() is None, p.stderr.read()
        time.sleep(0.5)
        p.send_signal(signal.SIGKILL)
        p.wait(timeout=10)
    finally:
        if p.poll() is None:
            p.kill()
    clip = read_bvh(out)            # whole: it parses, with the frames written up to the last flush
    assert clip.frames >= 20 and "l_elbow" in clip.skeleton.names
