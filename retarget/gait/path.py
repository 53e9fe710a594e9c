"""Walking paths on flat ground: a straight line at a heading, a circular arc, or a Cardinal spline through
waypoints, all parameterised by arc length (metres) so distance curves map straight onto them.

Ground plane is the H-Anim XZ plane (+Y up). Heading psi (rad) is measured about +Y from +Z (the way the humanoid
faces at rest): direction (sin psi, 0, cos psi); the walker's left is (cos psi, 0, -sin psi).
Beyond either end a path continues straight along its end tangent.
"""
from __future__ import annotations

import numpy as np

from ..errors import RetargetError
from ..splines import ArcLength, cardinal


class Path:
    """A ground path; ``point``, ``heading``, ``left`` take distances (N,) in metres."""

    def __init__(self, kind: str, origin=(0.0, 0.0), heading: float = 0.0, radius: float | None = None,
                 waypoints=None, tension: float = 0.0):
        self.kind = kind
        self.origin = np.asarray(origin, float).reshape(2)  # (x, z) of distance 0
        self.heading0 = float(heading)
        self.radius = radius
        if kind == "spline":
            w = np.asarray(waypoints, float)
            if w.ndim != 2 or w.shape[1] != 2 or len(w) < 2:
                raise RetargetError(f"path waypoints must be (K, 2) ground points (x, z), K >= 2; got {w.shape}")
            if np.any(np.linalg.norm(np.diff(w, axis=0), axis=1) < 1e-6):
                raise RetargetError("path waypoints must be distinct from their neighbours")
            self._w, self._tension = w, tension
            self._table = ArcLength(lambda u: cardinal(w, u, tension), 0.0, len(w) - 1.0, samples=400)
            self.length = float(self._table.length)
            self.origin = w[0]
        elif kind == "arc":
            if radius is None or radius == 0 or not np.isfinite(radius):
                raise RetargetError(f"a curved path needs a non-zero turn radius, got {radius}")
            self.length = np.inf
        elif kind == "line":
            self.length = np.inf
        else:
            raise RetargetError(f"unknown path kind {kind!r} (line, arc, spline)")

    # --- constructors -----------------------------------------------------------------------------------------
    @classmethod
    def straight(cls, heading: float = 0.0, origin=(0.0, 0.0)) -> "Path":
        return cls("line", origin, heading)

    @classmethod
    def arc(cls, radius: float, heading: float = 0.0, origin=(0.0, 0.0)) -> "Path":
        """A circle of ``radius`` m: positive turns left, negative turns right."""
        return cls("arc", origin, heading, radius=float(radius))

    @classmethod
    def through(cls, waypoints, tension: float = 0.0) -> "Path":
        """A Cardinal spline (seed eq. 7.14) through ground waypoints (K, 2) = (x, z), m."""
        return cls("spline", waypoints=waypoints, tension=tension)

    # --- evaluation -------------------------------------------------------------------------------------------
    def _spline_eval(self, s):
        s = np.asarray(s, float)
        sc = np.clip(s, 0.0, self.length)
        u = self._table.parameter(sc)
        p = cardinal(self._w, u, self._tension)
        du = 1e-4
        d = cardinal(self._w, np.minimum(u + du, len(self._w) - 1), self._tension) - \
            cardinal(self._w, np.maximum(u - du, 0), self._tension)
        psi = np.arctan2(d[..., 0], d[..., 1])
        over = s - sc  # continue straight beyond the ends
        p = p + over[..., None] * np.stack([np.sin(psi), np.cos(psi)], -1)
        return p, psi

    def heading(self, s) -> np.ndarray:
        """Heading (N,) rad at distances ``s``."""
        s = np.asarray(s, float)
        if self.kind == "line":
            return np.full(s.shape, self.heading0)
        if self.kind == "arc":
            return self.heading0 + s / self.radius
        return np.unwrap(self._spline_eval(s)[1]) if s.ndim == 1 else self._spline_eval(s)[1]

    def ground(self, s) -> np.ndarray:
        """Ground points (N, 2) = (x, z), m."""
        s = np.asarray(s, float)
        if self.kind == "line":
            return self.origin + s[..., None] * np.array([np.sin(self.heading0), np.cos(self.heading0)])
        if self.kind == "arc":
            r, h0 = self.radius, self.heading0
            h = h0 + s / r
            # centre of the turn lies to the walker's left at distance r (right for r < 0)
            cx, cz = self.origin[0] + r * np.cos(h0), self.origin[1] - r * np.sin(h0)
            return np.stack([cx - r * np.cos(h), cz + r * np.sin(h)], -1)
        return self._spline_eval(s)[0]

    def point(self, s, height=0.0, lateral=0.0) -> np.ndarray:
        """World points (N, 3): ``lateral`` m to the walker's left of the path at ``height`` m."""
        g = self.ground(s)
        h = self.heading(s)
        lat = np.asarray(lateral, float)
        x = g[..., 0] + lat * np.cos(h)
        z = g[..., 1] - lat * np.sin(h)
        return np.stack([x, np.broadcast_to(np.asarray(height, float), x.shape), z], -1)
