"""Cameras: look-at view, perspective projection, an orbit camera, and projection of points to pixels.

Matrices are numpy float64, row-major, acting on column vectors (``clip = P @ V @ [x, y, z, 1]``); upload them
transposed (GLSL mat4 is column-major). Pixel coordinates have the origin at the top-left, y down, like an image.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def look_at(eye, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    eye, target, up = (np.asarray(a, float) for a in (eye, target, up))
    f = target - eye
    f /= np.linalg.norm(f)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def perspective(fov_y: float, aspect: float, near: float, far: float) -> np.ndarray:
    """fov_y in radians."""
    f = 1.0 / np.tan(fov_y / 2)
    m = np.zeros((4, 4))
    m[0, 0], m[1, 1] = f / aspect, f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


@dataclass
class OrbitCamera:
    """A camera circling ``target`` (m): ``azimuth`` (rad) about +Y measured from +Z (0 looks at the humanoid's
    front), ``elevation`` (rad) above the horizon, ``distance`` (m), vertical field of view ``fov`` (rad)."""

    target: np.ndarray
    distance: float = 3.2
    azimuth: float = np.radians(30)
    elevation: float = np.radians(12)
    fov: float = np.radians(40)

    @property
    def eye(self) -> np.ndarray:
        ce = np.cos(self.elevation)
        d = np.array([ce * np.sin(self.azimuth), np.sin(self.elevation), ce * np.cos(self.azimuth)])
        return np.asarray(self.target, float) + self.distance * d

    def view(self) -> np.ndarray:
        return look_at(self.eye, self.target)

    def projection(self, aspect: float) -> np.ndarray:
        return perspective(self.fov, aspect, 0.05, 100.0)

    def view_proj(self, size) -> np.ndarray:
        w, h = size
        return self.projection(w / h) @ self.view()

    def orbit(self, d_azimuth: float, d_elevation: float) -> None:
        self.azimuth += d_azimuth
        self.elevation = float(np.clip(self.elevation + d_elevation, np.radians(-80), np.radians(85)))

    def zoom(self, factor: float) -> None:
        self.distance = float(np.clip(self.distance * factor, 0.3, 50.0))

    @classmethod
    def framing(cls, points, fov=np.radians(40), aspect=4 / 3, margin=1.15, **kw) -> "OrbitCamera":
        """A camera looking at the centre of ``points`` (N, 3) from far enough to see them all."""
        p = np.asarray(points, float).reshape(-1, 3)
        lo, hi = p.min(axis=0), p.max(axis=0)
        centre = 0.5 * (lo + hi)
        radius = 0.5 * float(np.linalg.norm(hi - lo))
        half = min(fov, 2 * np.arctan(np.tan(fov / 2) * aspect)) / 2
        return cls(centre, distance=margin * radius / np.sin(half), fov=fov, **kw)


def project(points, view_proj, size) -> np.ndarray:
    """World points (..., 3) -> pixel coordinates (..., 2), origin top-left, for an image ``size`` = (w, h)."""
    p = np.asarray(points, float)
    h4 = np.concatenate([p, np.ones(p.shape[:-1] + (1,))], axis=-1) @ np.asarray(view_proj).T
    ndc = h4[..., :2] / h4[..., 3:4]
    w, h = size
    return np.stack([(ndc[..., 0] + 1) * 0.5 * w, (1 - ndc[..., 1]) * 0.5 * h], axis=-1)
