"""A skin driven by motion, frame by frame: skinning matrices for the GPU, muscle offsets, the overlay layers and a
camera that keeps the body in view. Frames come from a clip (all at once, batched) or one at a time (live)."""
from __future__ import annotations

import numpy as np

from .camera import OrbitCamera
from .errors import ViewerError
from .overlay import muscle_layers, skeleton_layers, trajectory_layers, tracked_joints
from .renderer import FrameState

LAYERS = ("skin", "skeleton", "trajectories", "muscles")
#: farthest a shown body may reach from the origin, metres. The GPU skins in single precision, whose steps are
#: about a millimetre at 10 km: past that the skin falls apart or vanishes and the picture would be a lie.
MAX_REACH = 1e4
#: camera azimuths (rad about +Y from +Z, the humanoid's front) by name
VIEWS = {"three-quarter": np.radians(30), "front": 0.0, "side": np.radians(90), "back": np.pi}


class Scene:
    """``skin`` (a bound rig.skin.Skin) shown for motion of ``skeleton``; ``layers`` a subset of :data:`LAYERS`."""

    def __init__(self, skin, skeleton, layers=LAYERS):
        unknown = set(layers) - set(LAYERS)
        if unknown:
            raise ViewerError(f"unknown layer(s) {', '.join(sorted(unknown))}; choose from {', '.join(LAYERS)}")
        if skin.skeleton is None:
            raise ViewerError(f"skin {skin.name!r} is not bound to a skeleton")
        where = f"{skin.meta['source']}: " if skin.meta.get("source") else ""
        if not len(skin.vertices):
            raise ViewerError(f"{where}skin {skin.name!r} has no vertices; nothing to draw")
        reach = float(np.abs(skin.vertices).max())
        if not reach <= MAX_REACH:  # the same single-precision bound as the clip's (display_clip)
            raise ViewerError(f"{where}skin {skin.name!r} reaches {reach:.3g} m from the origin; the preview cannot "
                              f"show it past {MAX_REACH:g} m")
        self.skin, self.skeleton, self.layers = skin, skeleton, tuple(layers)
        self.bind_world = np.linalg.inv(skin.inverse_bind)
        self.tracked = tracked_joints(skin.skeleton)
        lo, hi = skin.vertices.min(axis=0), skin.vertices.max(axis=0)
        self.height = float(hi[1] - lo[1]) or 1.0
        self.paths = {k: np.zeros((0, 3)) for k in self.tracked}
        self.azimuth = VIEWS["three-quarter"]

    def set_view(self, name: str) -> None:
        """Look from one of :data:`VIEWS` (the humanoid faces +Z: "side" looks at its left side)."""
        if name not in VIEWS:
            raise ViewerError(f"unknown view {name!r}; choose from {', '.join(VIEWS)}")
        self.azimuth = VIEWS[name]

    # --- poses ----------------------------------------------------------------------------------------------
    def matrices(self, rotations, root_position, offsets=None) -> np.ndarray:
        """Skinning matrices (F, J, 4, 4) of the skin for F frames of the driving skeleton."""
        return self.skin.matrices(self.skeleton, rotations, root_position, offsets)

    def joint_positions(self, matrices) -> np.ndarray:
        """World positions (F, J, 3) of the skin's own skeleton for skinning matrices (F, J, 4, 4)."""
        return (np.asarray(matrices) @ self.bind_world)[..., :3, 3]

    def state(self, matrices, trail: int | None = None) -> FrameState:
        """The FrameState of one frame's skinning matrices (J, 4, 4); ``trail`` limits trajectories to the
        first ``trail`` samples of :attr:`paths` (None: all of them)."""
        m = np.asarray(matrices, float)
        overlays = []
        offsets = None
        muscles = self.skin.muscles
        if muscles is not None and "muscles" in self.layers and muscles.lines:
            offsets = muscles.displacement(m[None])[0]
            overlays += muscle_layers(muscles.control_points(m[None])[0])
        if "trajectories" in self.layers:
            overlays += trajectory_layers({k: p if trail is None else p[:trail] for k, p in self.paths.items()})
        if "skeleton" in self.layers:
            overlays += skeleton_layers(self.joint_positions(m[None])[0], self.skin.skeleton.parents)
        return FrameState(m, offsets, overlays, draw_skin="skin" in self.layers)

    # --- camera ---------------------------------------------------------------------------------------------
    def camera(self, pelvis, aspect: float) -> OrbitCamera:
        """A camera on the body at ``pelvis`` (3,) world position, seeing all of it with room around."""
        cam = OrbitCamera(np.array([pelvis[0], 0.48 * self.height, pelvis[2]]), azimuth=self.azimuth)
        half = min(cam.fov, 2 * np.arctan(np.tan(cam.fov / 2) * aspect)) / 2
        cam.distance = 0.78 * self.height / np.tan(half)
        return cam


class ClipScene(Scene):
    """A scene for a whole clip (or the frames ``frames`` = range of it): matrices are computed in one batch."""

    def __init__(self, skin, clip, layers=LAYERS, frames: range | None = None):
        super().__init__(skin, clip.skeleton, layers)
        frames = range(clip.frames) if frames is None else frames
        if len(frames) == 0:
            raise ViewerError(f"no frames selected (the clip has {clip.frames})")
        sel = np.asarray(list(frames))
        off = None if clip.offsets is None else clip.offsets[sel]
        self.frames = frames
        self.rate = clip.rate
        self.all_matrices = self.matrices(clip.rotations[sel], clip.root_position[sel], off)
        joints = self.joint_positions(self.all_matrices)
        self.paths = {k: joints[:, j] for k, j in self.tracked.items()}
        root = joints[:, self.tracked.get("pelvis", 0)]
        travel = np.ptp(root[:, [0, 2]], axis=0).max() if len(root) else 0.0
        # short moves keep one camera on the middle of the path; walks are followed (smoothed over ~1 s)
        if travel < 0.6 * self.height:
            self.pelvis = np.broadcast_to(0.5 * (root.min(axis=0) + root.max(axis=0)), root.shape)
        else:
            k = max(1, int(round(self.rate)))
            pad = np.pad(root, ((k, k), (0, 0)), mode="edge")
            kernel = np.ones(2 * k + 1) / (2 * k + 1)
            self.pelvis = np.stack([np.convolve(pad[:, a], kernel, mode="valid") for a in range(3)], axis=1)

    def __len__(self) -> int:
        return len(self.frames)

    def frame(self, i: int, aspect: float):
        """(FrameState, OrbitCamera) of the i-th selected frame."""
        return self.state(self.all_matrices[i], trail=None), self.camera(self.pelvis[i], aspect)


class LiveScene(Scene):
    """A scene fed one frame at a time (the realtime loop); trajectories keep the last ``trail`` frames."""

    def __init__(self, skin, skeleton, layers=LAYERS, trail: int = 90):
        super().__init__(skin, skeleton, layers)
        self.trail = trail
        self.last = None

    def frame(self, live, aspect: float):
        """(FrameState, OrbitCamera) for a rig pose ``live`` (a viewer.live.LiveFrame); None repeats the last."""
        if live is None:
            if self.last is None:
                raise ViewerError("no live frame has arrived yet")
            live = self.last
        self.last = live
        m = self.matrices(live.rotations[None], live.root_position[None])[0]
        joints = self.joint_positions(m[None])[0]
        for label, j in self.tracked.items():
            self.paths[label] = np.vstack([self.paths[label], joints[j]])[-self.trail:]
        pelvis = joints[self.tracked.get("pelvis", 0)]
        return self.state(m), self.camera(pelvis, aspect)


def display_clip(clip):
    """The clip as the preview shows it: H-Anim joint names (via rig.namemaps, so a CMU or Mixamo BVH gets the
    default body), metres (a body far outside 0.3-3 m tall is rescaled to 1.75 m) and feet on the floor y = 0.
    Returns (clip, notes): notes are one-line remarks for the user about what was changed. A clip that cannot be
    drawn (no frames, a body with no size, positions that are not finite or beyond :data:`MAX_REACH`) is a
    ViewerError, so no blank picture is ever written."""
    from rig import Clip, Skeleton
    from rig import namemaps

    notes = []
    skel = clip.skeleton
    if clip.frames == 0:
        raise ViewerError("the clip has no frames; nothing to draw")
    rest = np.vstack([skel.centers, skel.site_positions()])
    extent = float(np.ptp(rest, axis=0).max())
    if not extent > 0:
        raise ViewerError("every joint and site of the body is at one point; nothing to draw")
    kind, mapping = namemaps.detect(skel.names)
    names = [mapping.get(n, n) for n in skel.names]
    if len(set(names)) != len(names):  # a map folding two joints onto one name: keep the file's names
        names = list(skel.names)
    elif names != list(skel.names):
        notes.append(f"joint names mapped onto H-Anim with the {kind} map ({len(mapping)} joints)")
    k = 1.0
    size = skel.height or extent  # a body lying flat has no height but can still be shown
    if not 0.3 < size < 3.0:
        k = 1.75 / size
        notes.append(f"body is {size:.3g} units {'tall' if skel.height else 'long'}; shown scaled by {k:.4g} "
                     "to 1.75 m")
    new = Skeleton(names, skel.parents.copy(), skel.centers * k, skel.lower.copy(), skel.upper.copy(),
                   list(skel.segments), [type(s)(s.name, s.joint, s.offset * k) for s in skel.sites], skel.name)
    out = Clip(new, clip.rotations, clip.root_position * k, clip.rate,
               None if clip.offsets is None else clip.offsets * k, dict(clip.meta))
    pts = np.concatenate([out.positions(), out.site_positions()], axis=1)
    if not np.isfinite(pts).all():
        raise ViewerError("the clip's joint positions are not all finite; nothing to draw")
    low = float(np.min(pts[..., 1]))
    if abs(low) > 0.05 * 1.75:
        shift = np.array([0.0, -low, 0.0])
        out = Clip(new, out.rotations, out.root_position + shift, out.rate, out.offsets, out.meta)
        if out.offsets is not None:
            out.offsets[:, 0] += shift
        notes.append(f"{'lifted' if low < 0 else 'lowered'} by {abs(low):.3f} m to stand on the floor")
        pts = pts + shift
    reach = float(np.abs(pts).max())
    if reach > MAX_REACH:
        frame = int(np.argmax(np.abs(pts).reshape(len(pts), -1).max(axis=1)))
        raise ViewerError(f"the body reaches {reach:.3g} m from the origin at frame {frame}; the preview draws in "
                          f"single precision and cannot show it past {MAX_REACH:g} m")
    return out, notes
