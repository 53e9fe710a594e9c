"""retarget package."""
from .errors import RetargetError

__all__ = ["RetargetError"]
