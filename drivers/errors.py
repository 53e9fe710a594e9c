"""The drivers' exceptions: one base (:class:`BusError`) and what went wrong on the wire."""
from __future__ import annotations

from typing import Sequence


class BusError(Exception):
    """Something on the wire went wrong; the message says what to check."""


class PortError(BusError):
    """The serial port could not be opened or was lost."""


class NoReply(BusError):
    """One or more servos sent no (or a garbled) status packet. ``ids`` names them; ``partial`` holds the rest."""

    def __init__(self, message: str, ids: Sequence[int], partial: dict | None = None):
        super().__init__(message)
        self.ids = list(ids)
        self.partial = partial or {}


class ServoError(BusError):
    """A servo answered but refused the instruction (its status packet carried an error)."""

    def __init__(self, message: str, id: int, code: int):
        super().__init__(message)
        self.id, self.code = id, code
