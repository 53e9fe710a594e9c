"""Walk cycles and other motions (seed 7.4, Fig 7.9): locomotion parameters -> curves -> IK -> rig.Clip.

    from retarget.gait import walk
    result = walk(height=1.75, speed=1.3, duration=10.0)      # result.clip is a rig.Clip, H-Anim names
"""
from .determinants import Determinants
from .params import GaitTiming, timing
from .path import Path
from .walk import Walker, WalkResult, walk

__all__ = ["Determinants", "GaitTiming", "Path", "WalkResult", "Walker", "timing", "walk"]
