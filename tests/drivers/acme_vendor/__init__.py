"""Acme Robotics' A-series servos: a FICTIONAL vendor, added the way a real one would be, as one row in the protocol
table and this folder (codec, model table, bus class, simulator engine), with no edit anywhere else.

Importing the package registers its family, its models and its protocol row ``"acme"``.
"""
from drivers.protocols import Protocol, register_protocol

from .models import register

register()
PROTOCOL = register_protocol("acme", Protocol(
    bus=f"{__name__}.bus:AcmeBus", engine=f"{__name__}.engine:AcmeEngine", family="acme",
    default_model="acme-a1", sdk_bauds=(115_200, 1_000_000), homing_sign=None,
    help="Acme A-series (fictional, for the tests)"))
