"""CAN actuators: MIT-mode ("mini cheetah") motors (Damiao DM, CubeMars AK, ...) and CANopen CiA 402 drives on
python-can. Vendor ranges and reply layouts are data (:mod:`.vendors`); simulated motors live in ``drivers.can.sim``."""
from .errors import CanError, MotorFault, NoReply
from .mit import Command, Reply, clamp_command, pack_command, pack_reply, unpack_command, unpack_reply
from .mit_bus import MitBus
from .transport import open_can
from .vendors import VENDORS, Vendor, register_vendor, vendor

__all__ = ["CanError", "MotorFault", "NoReply", "Command", "Reply", "clamp_command", "pack_command", "pack_reply",
           "unpack_command", "unpack_reply", "MitBus", "open_can", "VENDORS", "Vendor", "register_vendor", "vendor"]
