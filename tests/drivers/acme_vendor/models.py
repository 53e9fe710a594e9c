"""The A-series control table (one family, two models): 1024 ticks over 300 degrees, little-endian, EEPROM below 24."""
from __future__ import annotations

import math

from drivers.behaviour import Behaviour
from drivers.models import Family, Model, Reg, register_family, register_model

TABLE = {
    "Model_Number": Reg(0, 2, "R"),
    "Firmware_Version": Reg(2, 1, "R", 1),
    "ID": Reg(3, 1, "RW", 1),
    "Baud_Rate": Reg(4, 1, "RW", 0),
    "Return_Delay_Time": Reg(5, 1, "RW", 0),
    "Status_Return_Level": Reg(6, 1, "RW", 2),
    "Min_Position_Limit": Reg(8, 2, "RW", 0),
    "Max_Position_Limit": Reg(10, 2, "RW", 1023),
    "Temperature_Limit": Reg(12, 1, "RW", 70),
    "Min_Voltage_Limit": Reg(13, 1, "RW", 45),
    "Max_Voltage_Limit": Reg(14, 1, "RW", 90),
    "Shutdown": Reg(15, 1, "RW", 0x24),
    "Torque_Enable": Reg(24, 1, "RW", 0),
    "Goal_Position": Reg(26, 2, "RW", 512),
    "Goal_Velocity": Reg(28, 2, "RW", 0),
    "Present_Position": Reg(32, 2, "R"),
    "Present_Velocity": Reg(34, 2, "R"),
    "Present_Load": Reg(36, 2, "R"),
    "Present_Voltage": Reg(38, 1, "R"),
    "Present_Temperature": Reg(39, 1, "R"),
    "Moving": Reg(40, 1, "R"),
    "Status": Reg(41, 1, "R"),
}
SIGNED = {"Goal_Velocity": ("twos", 16), "Present_Velocity": ("twos", 16), "Present_Load": ("twos", 16)}
BAUD = {0: 1_000_000, 1: 115_200}
HW_ERRORS = {"voltage": 0x01, "overheat": 0x04, "overload": 0x20}
# refuses EEPROM writes with torque on; a potentiometer, so no turning on past the ends; wheel mode is both limits 0
BEHAVIOUR = Behaviour(eeprom_rule="torque", shutdown_reg="Shutdown", temp_limit_reg="Temperature_Limit",
                      velocity_mode=None, potentiometer=True, profile_accel_reg=None)
FAMILY = Family("acme", TABLE, SIGNED, 24, "little", BAUD, HW_ERRORS, 2e-6, BEHAVIOUR)

TICK = (300 / 1024) * math.pi / 180   # rad per tick
UNITS = {"position": TICK, "velocity": TICK, "load": 0.001, "voltage": 0.1, "temperature": 1.0, "return_delay": 2e-6}
MODELS = [Model("acme-a1", 0xAC01, FAMILY, 1024 * 360 / 300, 512, 0, 1023, UNITS, 0.5, 6.0, 6.0),
          Model("acme-a2", 0xAC02, FAMILY, 1024 * 360 / 300, 512, 0, 1023, UNITS, 1.2, 4.0, 6.0)]


def register() -> None:
    register_family(FAMILY)
    for m in MODELS:
        register_model(m)
