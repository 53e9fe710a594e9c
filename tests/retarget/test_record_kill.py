"""A recorder killed with SIGKILL loses at most one flush interval (and the gap to the message that ends it)."""
import os
import signal
import subprocess
import sys
import textwrap

import numpy as np

from retarget.record import FLUSH_INTERVAL, read_recording

CHILD = textwrap.dedent("""
    import sys, time
    from retarget.record import McapRecorder
    rec = McapRecorder(sys.argv[1])
    k = 0
    while True:                       # a 100 Hz reader on the real clock, until it is killed
        t = rec.clock()
        rec.joints("arm", ["a", "b"], [0.01 * k, -0.01 * k], t_loop=0.01 * k, t_read=t)
        print(rec.ns(t), flush=True)  # what was handed to the recorder, for the parent to compare
        k += 1
        time.sleep(0.01)
""")


def test_sigkill_loses_at_most_one_flush_interval(tmp_path):
    out = tmp_path / "killed.mcap"
    p = subprocess.Popen([sys.executable, "-c", CHILD, str(out)], stdout=subprocess.PIPE, text=True,
                         env=dict(os.environ, PYTHONUNBUFFERED="1"))
    produced = []
    try:
        while len(produced) < 60:     # several flush intervals in, at a moment the child does not expect
            produced.append(int(p.stdout.readline()))
        os.kill(p.pid, signal.SIGKILL)
        rest, _ = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    produced += [int(x) for x in rest.split()]
    assert p.returncode == -signal.SIGKILL
    r = read_recording(out)
    assert not r.complete                                     # no summary: the writer never finished
    track = r.joints("arm")
    on_disk = r.start_ns + int(round(track.t[-1] * 1e9))
    # every message handed over before the last flush is there, in order, with its values
    n = len(track.t)
    np.testing.assert_allclose(track.values[:, 0], 0.01 * np.arange(n))
    # the messages lost were handed over after the last flush: less than one interval after it, and the flush came
    # with the message before them, so the loss is below the interval plus the largest gap between two messages
    gap = int(np.diff(produced).max())
    assert produced[-1] - on_disk <= FLUSH_INTERVAL * 1e9 + gap
    assert FLUSH_INTERVAL <= 0.05                             # the 100 ms promise, with room for one 50 ms gap
