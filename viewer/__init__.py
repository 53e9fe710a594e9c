"""The picture: the skinned body previewed with moderngl, offscreen through EGL or in a window.

context   EGL standalone context (ViewerError when there is none)
camera    look-at, perspective, orbit camera, projection to pixels
renderer  GPU skinning (LBS or DQS in the vertex shader), lit body, floor grid, shadow, overlay lines
overlay   skeleton, trajectory and action-line layers
scene     a skin driven by a clip (ClipScene) or by live frames (LiveScene); display_clip
live      LiveFrame, FrameBox (the realtime loop pushes, the preview pulls), demo_motion
export    PNG / GIF / MP4 writers
window    moderngl-window preview with orbit camera and play/pause

Imports only :mod:`rig` of the marionette packages. Submodules load moderngl on first use, not here.
"""
from .errors import ViewerError

__all__ = ["ViewerError"]
