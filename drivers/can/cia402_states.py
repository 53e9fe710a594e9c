"""The CiA 402 power state machine as data: the statusword of each state and the controlword of each transition.

Both sides read this table: the simulated drive enforces it (a command that is not a transition from the present
state changes nothing), and the master walks it to Operation Enabled and back.
"""
from __future__ import annotations

# state -> (statusword mask, value), CiA 402 table 30
STATES = {
    "NOT READY TO SWITCH ON": (0x4F, 0x00),
    "SWITCH ON DISABLED": (0x4F, 0x40),
    "READY TO SWITCH ON": (0x6F, 0x21),
    "SWITCHED ON": (0x6F, 0x23),
    "OPERATION ENABLED": (0x6F, 0x27),
    "QUICK STOP ACTIVE": (0x6F, 0x07),
    "FAULT REACTION ACTIVE": (0x4F, 0x0F),
    "FAULT": (0x4F, 0x08),
}
# command -> (controlword mask, value), CiA 402 table 28
COMMANDS = {
    "shutdown": (0x87, 0x06),
    "switch on": (0x8F, 0x07),
    "disable voltage": (0x82, 0x00),
    "quick stop": (0x86, 0x02),
    "disable operation": (0x8F, 0x07),
    "enable operation": (0x8F, 0x0F),
}
CONTROLWORD = {"shutdown": 0x06, "switch on": 0x07, "disable voltage": 0x00, "quick stop": 0x02,
               "disable operation": 0x07, "enable operation": 0x0F, "fault reset": 0x80}
# (from state, command) -> to state; fault reset is the 0 -> 1 edge of bit 7, handled apart
TRANSITIONS = {
    ("SWITCH ON DISABLED", "shutdown"): "READY TO SWITCH ON",
    ("READY TO SWITCH ON", "switch on"): "SWITCHED ON",
    ("READY TO SWITCH ON", "disable voltage"): "SWITCH ON DISABLED",
    ("READY TO SWITCH ON", "quick stop"): "SWITCH ON DISABLED",
    ("SWITCHED ON", "enable operation"): "OPERATION ENABLED",
    ("SWITCHED ON", "shutdown"): "READY TO SWITCH ON",
    ("SWITCHED ON", "disable voltage"): "SWITCH ON DISABLED",
    ("SWITCHED ON", "quick stop"): "SWITCH ON DISABLED",
    ("OPERATION ENABLED", "disable operation"): "SWITCHED ON",
    ("OPERATION ENABLED", "shutdown"): "READY TO SWITCH ON",
    ("OPERATION ENABLED", "disable voltage"): "SWITCH ON DISABLED",
    ("OPERATION ENABLED", "quick stop"): "QUICK STOP ACTIVE",
    ("QUICK STOP ACTIVE", "disable voltage"): "SWITCH ON DISABLED",
    ("QUICK STOP ACTIVE", "enable operation"): "OPERATION ENABLED",
}
# the command that takes each state one step toward Operation Enabled / toward Switch On Disabled
TOWARD_ENABLED = {"SWITCH ON DISABLED": "shutdown", "READY TO SWITCH ON": "switch on",
                  "SWITCHED ON": "enable operation", "QUICK STOP ACTIVE": "disable voltage"}
TOWARD_DISABLED = {"OPERATION ENABLED": "disable voltage", "SWITCHED ON": "disable voltage",
                   "READY TO SWITCH ON": "disable voltage", "QUICK STOP ACTIVE": "disable voltage"}
STATUS_BITS = {"target_reached": 1 << 10, "set_point_ack": 1 << 12}
NEW_SET_POINT = 1 << 4      # controlword, profile position mode
FAULT_RESET = 1 << 7


def state_of(statusword: int) -> str:
    for name, (mask, value) in STATES.items():
        if statusword & mask == value:
            return name
    return "UNKNOWN"


def statusword_of(state: str) -> int:
    return STATES[state][1]


def command_of(controlword: int, state: str) -> str | None:
    """The transition ``controlword`` asks for from ``state`` (None when it asks for none from there)."""
    for (frm, name), _ in TRANSITIONS.items():
        mask, value = COMMANDS[name]
        if frm == state and controlword & mask == value:
            return name
    return None
