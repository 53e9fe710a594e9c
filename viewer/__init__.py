"""viewer package."""
from .errors import ViewerError

__all__ = ["ViewerError"]
