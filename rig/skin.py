"""A skin: a triangle mesh bound to skeleton joints with at most four weights per vertex (seed 7.5.3)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import RigError


@dataclass
class Skin:
    """vertices (V, 3) rest positions in the skeleton's frame and units; faces (T, 3) vertex indices;
    joints (V, 4) joint indices into the skeleton; weights (V, 4), each row summing to 1 (unused slots 0)."""

    vertices: np.ndarray
    faces: np.ndarray
    joints: np.ndarray
    weights: np.ndarray

    def __post_init__(self):
        self.vertices = np.asarray(self.vertices, np.float64).reshape(-1, 3)
        self.faces = np.asarray(self.faces, np.int64).reshape(-1, 3)
        v = len(self.vertices)
        self.joints = np.asarray(self.joints, np.int64).reshape(v, 4)
        self.weights = np.asarray(self.weights, np.float64).reshape(v, 4)
        if len(self.faces) and (self.faces.min() < 0 or self.faces.max() >= v):
            raise RigError("skin faces index vertices that do not exist")

    @classmethod
    def from_influences(cls, vertices, faces, influences: list[dict[int, float]]) -> "Skin":
        """Build from per-vertex {joint: weight}; keeps the four largest weights and renormalises."""
        v = len(vertices)
        joints = np.zeros((v, 4), np.int64)
        weights = np.zeros((v, 4))
        for i, inf in enumerate(influences):
            top = sorted(inf.items(), key=lambda kv: -kv[1])[:4]
            for k, (j, w) in enumerate(top):
                joints[i, k], weights[i, k] = j, w
        s = weights.sum(axis=1, keepdims=True)
        weights = np.divide(weights, s, out=np.zeros_like(weights), where=s > 0)
        return cls(vertices, faces, joints, weights)

    @property
    def unattached(self) -> np.ndarray:
        """Indices of vertices bound to no joint (all weights zero): the holes seed 7.5.3.2 warns about."""
        return np.flatnonzero(self.weights.sum(axis=1) <= 0)
