""":func:`open_bus`: a bus of any protocol in the table (:mod:`drivers.protocols`) on a device path, pty path or URL.

The bus class is imported by the module path its row names, so opening a Feetech bus never imports the Dynamixel
SDK, and a vendor registered at run time is opened the same way as the shipped ones.
"""
from __future__ import annotations

from typing import TYPE_CHECKING
from urllib.parse import urlsplit

from .errors import BusError
from .latency import default_latency_ms, latency_notes
from .protocols import load, protocol as protocol_row

if TYPE_CHECKING:
    from .bus import Bus


def open_bus(port: str, protocol: str, baud: int = 1_000_000, *, latency_ms: float | None = None) -> Bus:
    """A bus on a device path (``/dev/ttyUSB0``), a pty path, or a URL (``sim://dynamixel2?...``).

    ``latency_ms`` is the reply allowance per transaction (ms); by default it comes from the port (a USB adapter's
    latency timer, see :mod:`drivers.latency`).
    """
    row = protocol_row(protocol)
    if "://" in port and not urlsplit(port).scheme:
        raise BusError(f"bad bus URL {port!r}")
    cls = load(row.bus)
    bus = cls(port, baud, latency_ms=default_latency_ms(port) if latency_ms is None else latency_ms)
    bus.notes = latency_notes(port)
    return bus
