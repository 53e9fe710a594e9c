"""Overlay layers drawn over the body: the skeleton (x-ray), trajectory curves of pelvis and ankles (seed Figs 7.5
and 7.17) and the muscles' action lines (Fig 7.11). The floor grid itself is drawn by the floor shader."""
from __future__ import annotations

import numpy as np

from .renderer import Lines

BONE = (0.10, 0.16, 0.30, 0.95)
JOINT = (0.95, 0.80, 0.15, 1.0)
MUSCLE = (0.80, 0.10, 0.10, 0.95)
TRAJECTORY = {"pelvis": (0.15, 0.55, 0.20, 1.0), "l_ankle": (0.15, 0.35, 0.85, 1.0),
              "r_ankle": (0.85, 0.30, 0.15, 1.0)}
#: joints whose paths are drawn, by label, with the names tried in order
TRACKED = {"pelvis": ("sacroiliac", "humanoid_root"), "l_ankle": ("l_talocrural",), "r_ankle": ("r_talocrural",)}


def skeleton_layers(positions, parents, width: float = 3.0) -> list[Lines]:
    """Bones as thick lines and joints as dots, drawn through the body. positions (J, 3), parents (J,)."""
    positions = np.asarray(positions, float)
    child = np.flatnonzero(np.asarray(parents) >= 0)
    seg = np.stack([positions[np.asarray(parents)[child]], positions[child]], axis=1)
    dots = np.stack([positions, positions], axis=1)
    return [Lines(seg, np.array(BONE), width, on_top=True), Lines(dots, np.array(JOINT), 2.4 * width, True, True)]


def tracked_joints(skeleton) -> dict[str, int]:
    """Label -> joint index of the joints whose trajectories are drawn (those the skeleton has)."""
    out = {}
    for label, names in TRACKED.items():
        for n in names:
            if n in skeleton:
                out[label] = skeleton.index(n)
                break
    return out


def trajectory_layers(paths: dict[str, np.ndarray], width: float = 2.0) -> list[Lines]:
    """Polylines through each path (N, 3), in world space, drawn through the body like the seed's figures."""
    layers = []
    for label, p in paths.items():
        p = np.asarray(p, float)
        if len(p) < 2:
            continue
        layers.append(Lines(np.stack([p[:-1], p[1:]], axis=1), np.array(TRAJECTORY.get(label, BONE)), width,
                            on_top=True))
    return layers


def muscle_layers(control_points, width: float = 1.5) -> list[Lines]:
    """Action lines (L, P, 3) as polylines through their control points, drawn through the body."""
    cp = np.asarray(control_points, float)
    if cp.size == 0:
        return []
    seg = np.stack([cp[:, :-1], cp[:, 1:]], axis=2).reshape(-1, 2, 3)
    keep = np.linalg.norm(seg[:, 1] - seg[:, 0], axis=1) > 1e-9
    pts = cp.reshape(-1, 3)
    return [Lines(seg[keep], np.array(MUSCLE), width, on_top=True),
            Lines(np.stack([pts, pts], 1), np.array(MUSCLE), 2 * width, True, True)]
