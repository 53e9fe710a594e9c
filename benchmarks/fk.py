"""Forward-kinematics throughput on the LOA 2 humanoid (71 joints), batched, against a per-frame numpy loop.

Prints one JSON object. Baseline: the same FK written the obvious way, one frame at a time with 4x4 numpy matrices.
Run: .venv/bin/python benchmarks/fk.py
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import best_of, machine  # noqa: E402

from rig import forward_kinematics, humanoid  # noqa: E402
from rig.rotation import quat_to_matrix  # noqa: E402


def per_frame_baseline(skel, rot_m, root):
    """One frame at a time, 4x4 homogeneous matrices: what a first version would do."""
    out = np.empty((len(rot_m), len(skel), 4, 4))
    off = skel.offsets
    for f in range(len(rot_m)):
        for j in range(len(skel)):
            local = np.eye(4)
            local[:3, :3] = rot_m[f, j]
            local[:3, 3] = root[f] if j == 0 else off[j]
            out[f, j] = local if j == 0 else out[f, skel.parents[j]] @ local
    return out


def main():
    skel = humanoid(2)
    rng = np.random.default_rng(0)
    results = []
    for batch in (1, 100, 1000, 10000):
        q = rng.normal(size=(batch, len(skel), 4))
        q /= np.linalg.norm(q, axis=-1, keepdims=True)
        root = rng.normal(size=(batch, 3))
        t = best_of(lambda: forward_kinematics(skel, q, root), repeat=5)
        results.append({"batch": batch, "seconds": t, "frames_per_s": batch / t})
    q = rng.normal(size=(200, len(skel), 4))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    root = rng.normal(size=(200, 3))
    rot_m = quat_to_matrix(q)
    tb = best_of(lambda: per_frame_baseline(skel, rot_m, root), repeat=3)
    err = float(np.abs(per_frame_baseline(skel, rot_m, root) - forward_kinematics(skel, q, root)).max())
    best = max(r["frames_per_s"] for r in results)
    print(json.dumps({
        "benchmark": "fk", "skeleton": "hanim_loa2", "joints": len(skel), "batched": results,
        "baseline": {"name": "per-frame numpy 4x4 loop", "frames_per_s": 200 / tb, "max_abs_diff_m": err},
        "speedup_vs_baseline": best / (200 / tb), "machine": machine()}, indent=1))


if __name__ == "__main__":
    main()
