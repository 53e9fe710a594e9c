"""How a servo family behaves beyond its control table, as data: which register does what, and the rules a servo
applies to writes. The simulator (:mod:`drivers.sim`) reads these instead of branching on the family's name, so a
new family is a table and a :class:`Behaviour`, not a branch.

The defaults are a Feetech STS-like servo; each field says which series differ.
"""
from __future__ import annotations

from dataclasses import dataclass, field

#: quantity -> the register a servo shows it in (a register the table lacks is skipped)
FEETECH_PRESENT = {"position": "Present_Position", "velocity": "Present_Velocity", "load": "Present_Load",
                   "current": "Present_Current", "voltage": "Present_Voltage", "temperature": "Present_Temperature",
                   "moving": "Moving", "alarms": "Status", "registered": "Registered"}


@dataclass(frozen=True)
class Behaviour:
    # EEPROM writes: "torque" refuses them while torque is on (Dynamixel X), "lock" while Lock is set (AX),
    # "volatile_when_locked" takes them but keeps them over a power cycle only while Lock is 0 (Feetech)
    eeprom_rule: str = "volatile_when_locked"
    shutdown_reg: str = "Unloading_Condition"        # alarm bits that drop torque (Dynamixel: Shutdown)
    temp_limit_reg: str = "Max_Temperature_Limit"    # Dynamixel: Temperature_Limit
    limit_regs: tuple[str, str] = ("Min_Position_Limit", "Max_Position_Limit")   # AX: CW/CCW_Angle_Limit
    reverse_reg: str | None = None       # register whose bit 0 reverses the direction (X: Drive_Mode)
    # Operating_Mode value of velocity control; None: velocity ("wheel") mode is both limits 0 (AX, SCS)
    velocity_mode: int | None = 1
    refuses_goal_outside_limits: bool = False   # answer a goal outside the limits with an error (X, AX)
    # Operating_Mode value in which that refusal applies; None: whenever a limit is set (AX)
    position_mode: int | None = None
    potentiometer: bool = False          # the shaft stops at the ends of travel instead of turning on (AX, SCS)
    profile_velocity_reg: str = "Goal_Velocity"      # speed cap of a position move (X: Profile_Velocity)
    profile_accel_reg: str | None = "Acceleration"   # its acceleration cap; None: none (AX)
    goal_velocity_reg: str = "Goal_Velocity"         # commanded speed in velocity control (AX: Moving_Speed)
    voltage_alarm_latches: bool = False  # the voltage alarm stays until reboot (X) instead of while it lasts
    signed_current: bool = False         # Present current carries the sign of the load (X) or only its size
    present: dict[str, str] = field(default_factory=lambda: dict(FEETECH_PRESENT))
    # the bus watchdog (X: Bus_Watchdog, in 20 ms units); None: the servos have none (Feetech, AX)
    watchdog_reg: str | None = None
    watchdog_unit: float = 0.02
    watchdog_goals: tuple[str, ...] = ("Goal_PWM", "Goal_Current", "Goal_Velocity", "Goal_Position")  # refused once it fired
