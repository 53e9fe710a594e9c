"""The CiA 402 object dictionary both sides agree on: what a position-controlled drive must have for this toolkit.

Built in code rather than read from an EDS file, so the simulated drive and the master share one definition; a
real drive's EDS (``eds=`` on :class:`~drivers.can.cia402.Cia402Bus`) replaces it.
"""
from __future__ import annotations

from canopen import objectdictionary as od
from canopen.objectdictionary import datatypes as dt

CONTROLWORD, STATUSWORD = 0x6040, 0x6041
MODE, MODE_DISPLAY = 0x6060, 0x6061
POSITION_ACTUAL, VELOCITY_ACTUAL, TORQUE_ACTUAL = 0x6064, 0x606C, 0x6077
TARGET_POSITION, PROFILE_VELOCITY, PROFILE_ACCELERATION = 0x607A, 0x6081, 0x6083
ERROR_REGISTER, ERROR_CODE, HEARTBEAT_TIME = 0x1001, 0x603F, 0x1017
RPDO1_COM, RPDO1_MAP, TPDO1_COM, TPDO1_MAP = 0x1400, 0x1600, 0x1800, 0x1A00

MODES = {"profile_position": 1, "cyclic_synchronous_position": 8}


def _var(name, index, sub, kind, access="rw", default=0):
    v = od.ODVariable(name, index, sub)
    v.data_type, v.access_type, v.default = kind, access, default
    return v


def _record(name, index, members):
    rec = od.ODRecord(name, index)
    for sub, (mname, kind, default) in enumerate(members):
        if mname:
            rec.add_member(_var(mname, index, sub, kind, "rw", default))
    return rec


def _pdo(od_, com, mapping, name, cob_id, entries):
    od_.add_object(_record(f"{name} communication parameter", com,
                           [("Highest sub-index supported", dt.UNSIGNED8, 5), ("COB-ID", dt.UNSIGNED32, cob_id),
                            ("Transmission type", dt.UNSIGNED8, 1), ("Inhibit time", dt.UNSIGNED16, 0),
                            (None, None, None), ("Event timer", dt.UNSIGNED16, 0)]))
    od_.add_object(_record(f"{name} mapping parameter", mapping,
                           [("Number of entries", dt.UNSIGNED8, len(entries))] +
                           [(f"Mapping entry {k}", dt.UNSIGNED32, entries[k - 1] if k <= len(entries) else 0)
                            for k in range(1, 9)]))


def map_entry(index: int, sub: int, bits: int) -> int:
    return index << 16 | sub << 8 | bits


def cia402_dictionary(node_id: int) -> od.ObjectDictionary:
    """The objects a drive (simulated or real) exposes to :class:`~drivers.can.cia402.Cia402Bus`."""
    d = od.ObjectDictionary()
    d.node_id = node_id
    for args in (("Device type", 0x1000, 0, dt.UNSIGNED32, "ro", 0x00020192),     # CiA 402 servo drive
                 ("Error register", ERROR_REGISTER, 0, dt.UNSIGNED8, "ro", 0),
                 ("Producer heartbeat time", HEARTBEAT_TIME, 0, dt.UNSIGNED16, "rw", 0),
                 ("Error code", ERROR_CODE, 0, dt.UNSIGNED16, "ro", 0),
                 ("Controlword", CONTROLWORD, 0, dt.UNSIGNED16, "rw", 0),
                 ("Statusword", STATUSWORD, 0, dt.UNSIGNED16, "ro", 0),
                 ("Modes of operation", MODE, 0, dt.INTEGER8, "rw", 0),
                 ("Modes of operation display", MODE_DISPLAY, 0, dt.INTEGER8, "ro", 0),
                 ("Position actual value", POSITION_ACTUAL, 0, dt.INTEGER32, "ro", 0),
                 ("Velocity actual value", VELOCITY_ACTUAL, 0, dt.INTEGER32, "ro", 0),
                 ("Torque actual value", TORQUE_ACTUAL, 0, dt.INTEGER16, "ro", 0),
                 ("Target position", TARGET_POSITION, 0, dt.INTEGER32, "rw", 0),
                 ("Profile velocity", PROFILE_VELOCITY, 0, dt.UNSIGNED32, "rw", 0),
                 ("Profile acceleration", PROFILE_ACCELERATION, 0, dt.UNSIGNED32, "rw", 0)):
        d.add_object(_var(*args))
    _pdo(d, RPDO1_COM, RPDO1_MAP, "RPDO1", 0x200 + node_id,
         [map_entry(CONTROLWORD, 0, 16), map_entry(TARGET_POSITION, 0, 32)])
    _pdo(d, TPDO1_COM, TPDO1_MAP, "TPDO1", 0x180 + node_id,
         [map_entry(STATUSWORD, 0, 16), map_entry(POSITION_ACTUAL, 0, 32)])
    return d
