"""Skin preview speed: frames/s of 640x480 offscreen frames (EGL) for the default skin (~17k vertices) and a
40k-vertex skin, skinning in the vertex shader (GPU) against skinning in numpy and uploading the mesh each frame
(the baseline, measured in the same run). Prints one JSON object;
``bare_draw_no_msaa_no_floor`` repeats both without MSAA, floor and shadow, where skinning is a larger share.

    .venv/bin/python benchmarks/viewer.py [--frames N]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from rig import Clip, humanoid  # noqa: E402
from rig.skin_default import default_skin  # noqa: E402
from rig.skinning import lbs  # noqa: E402
from viewer.context import create_context, renderer_string  # noqa: E402
from viewer.renderer import FrameState, Renderer  # noqa: E402
from viewer.scene import ClipScene  # noqa: E402


def motion(skel, frames=30):
    t = np.arange(frames) / 30
    ph = 2 * np.pi * t
    e = np.zeros((frames, len(skel), 3))
    for name, axis, amp in (("l_hip", 0, -0.5), ("r_hip", 0, 0.5), ("l_knee", 0, 0.6), ("l_shoulder", 0, 0.4),
                            ("r_elbow", 0, -0.8)):
        e[:, skel.index(name), axis] = amp * np.sin(ph)
    return Clip.from_euler(skel, e, "XYZ", rate=30)


def bench(skin, clip, ctx, n, size=(640, 480), samples=4, floor=True, chunk=5):
    """Frames/s drawing ``skin`` as `marionette render` does (MSAA, floor and shadow; ``samples``=0 and
    ``floor``=False give the bare skinned draw). GPU and baseline frames alternate in chunks of ``chunk`` so
    that load from other work on the machine falls on both alike."""
    scene = ClipScene(skin, clip, layers=("skin",))
    r = Renderer(skin, size, ctx=ctx, samples=samples, cull=True)
    frames = [scene.frame(i, size[0] / size[1]) for i in range(len(scene))]
    eye = np.broadcast_to(np.eye(4), (len(skin.skeleton), 4, 4))
    normals = skin.rest_normals()
    r.render(*frames[0], floor=floor)  # warm up (shader compile, first allocation)
    gpu_s = cpu_s = skin_s = 0.0
    for start in range(0, n, chunk):
        ks = range(start, min(n, start + chunk))
        r.set_vertices(skin.vertices, normals)
        t0 = time.perf_counter()
        for i in ks:
            r.render(*frames[i % len(frames)], floor=floor)
        gpu_s += time.perf_counter() - t0
        # baseline: numpy LBS of every vertex, then the mesh uploaded and drawn with identity bones
        t0 = time.perf_counter()
        for i in ks:
            state, cam = frames[i % len(frames)]
            a = time.perf_counter()
            pos, nrm = lbs(skin.vertices, skin.joints, skin.weights, state.matrices, normals)
            skin_s += time.perf_counter() - a
            r.set_vertices(pos, nrm)
            r.render(FrameState(eye), cam, floor=floor)
        cpu_s += time.perf_counter() - t0
    r.set_vertices(skin.vertices, normals)
    # skinning alone: vertex shader with transform feedback against numpy
    m = frames[0][0].matrices
    r.skin_on_gpu(m)
    t0 = time.perf_counter()
    for _ in range(n):
        r.skin_on_gpu(m)
    tf = (time.perf_counter() - t0) / n
    r.release()
    gpu, cpu = n / gpu_s, n / cpu_s
    return {"vertices": len(skin.vertices), "triangles": len(skin.faces), "bones": len(skin.skeleton),
            "fps_gpu_skinning": round(gpu, 1), "fps_numpy_skinning_baseline": round(cpu, 1),
            "speedup_vs_baseline": round(gpu / cpu, 2),
            "skin_only_ms_numpy": round(1000 * skin_s / n, 2), "skin_only_ms_gpu_readback": round(1000 * tf, 2)}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=60)
    args = ap.parse_args()
    skel = humanoid(1)
    clip = motion(skel)
    ctx = create_context()
    t0 = time.perf_counter()
    default = default_skin(skel)
    build = time.perf_counter() - t0
    dense = default_skin(skel, vertices=40_000)
    out = {"benchmark": "viewer", "size": "640x480", "frames": args.frames, "renderer": renderer_string(ctx),
           "machine": {"nproc": os.cpu_count(), "python": platform.python_version(), "platform": platform.platform()},
           "baseline": "numpy LBS on the CPU + mesh upload each frame, same renderer, same run",
           "default_skin_build_s": round(build, 3),
           "default_skin": bench(default, clip, ctx, args.frames),
           "skin_40k": bench(dense, clip, ctx, args.frames),
           "bare_draw_no_msaa_no_floor": {"default_skin": bench(default, clip, ctx, args.frames, samples=0,
                                                                floor=False),
                                          "skin_40k": bench(dense, clip, ctx, args.frames, samples=0, floor=False)}}
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
