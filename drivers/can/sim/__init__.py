"""Simulated CAN actuators that speak the real frames: MIT-mode motors (:class:`SimMitBus`) and a CiA 402 drive."""
from .endpoint import SimMitBus
from .motor import PHYSICAL, Physical, SimMotor

__all__ = ["SimMitBus", "SimMotor", "Physical", "PHYSICAL"]
