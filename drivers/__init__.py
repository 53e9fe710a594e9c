"""drivers: servo buses in register counts (:func:`open_bus`), motor groups in radians (:class:`MotorGroup`),
per-joint calibration, and simulated endpoints (``drivers.sim``)."""
from .bus import Bus, NoReply, PortError, ServoError, open_bus
from .calibration import CalibrationError, CalibrationTable, JointCalibration
from .errors import BusError
from .motors import Joint, LimitError, MotorGroup

__all__ = ["BusError", "Bus", "NoReply", "PortError", "ServoError", "open_bus", "CalibrationError",
           "CalibrationTable", "JointCalibration", "Joint", "LimitError", "MotorGroup"]
