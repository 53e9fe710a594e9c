"""drivers package."""
from .errors import BusError

__all__ = ["BusError"]
