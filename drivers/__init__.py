"""drivers: servo buses in register counts (:func:`open_bus`), the tick math of calibration, and simulated
endpoints (``drivers.sim``). Radians, limits and profiles live one room up, in ``robot``."""
from .bus import Bus, NoReply, PortError, ServoError, open_bus
from .calibration import CalibrationError, CalibrationTable, JointCalibration
from .errors import BusError

__all__ = ["BusError", "Bus", "NoReply", "PortError", "ServoError", "open_bus", "CalibrationError",
           "CalibrationTable", "JointCalibration"]
