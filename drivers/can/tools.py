"""What the command line does with MIT-mode CAN motors: serve simulated ones, and scan a bus for real ones."""
from __future__ import annotations

import json
import signal
import sys
import threading

from ..sim.bus import parse_ids
from .mit_bus import MitBus
from .sim.endpoint import SimMitBus
from .transport import LOOPBACK_GROUP
from .vendors import vendor as vendor_row


def can_ids(spec) -> list[int]:
    """``"1-12"``, ``"1,3,5-7"`` or ints -> sorted standard CAN ids."""
    return parse_ids(spec, 1, 0x7FF, "CAN")


def serve(interface: str = "udp_multicast", channel=None, vendor: str = "damiao-dm4310", ids="1", *,
          master_id: int | None = None, reply_id_offset: int | None = None, faults: str = "", out=None,
          stop: threading.Event | None = None) -> int:
    """Simulated motors on ``interface``/``channel`` until SIGINT or SIGTERM (or until ``stop`` is set, for a caller
    that serves from a thread); prints one JSON line first, flushed, ``{"interface", "channel", "vendor", "ids",
    "reply_id_offset", "master_id"}`` (reply id = motor id + reply_id_offset, or master_id for all), returns 0."""
    out = out or sys.stdout
    row = vendor_row(vendor)
    ids = can_ids(ids)
    if interface == "udp_multicast":
        channel = channel or LOOPBACK_GROUP
    sim = SimMitBus(interface, channel, row, ids, master_id=master_id, reply_id_offset=reply_id_offset,
                    faults=faults)
    stop = stop or threading.Event()
    old = {}
    if threading.current_thread() is threading.main_thread():
        old = {sig: signal.signal(sig, lambda *_: stop.set()) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        line = {"interface": interface, "channel": channel, "vendor": row.name, "ids": ids,
                "reply_id_offset": None if master_id is not None else sim.reply_id_offset, "master_id": master_id}
        print(json.dumps(line), file=out, flush=True)
        sim.serve(stop)
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
        sim.close()
    return 0


def scan(interface: str, channel=None, vendor: str = "damiao-dm4310", ids="1-16", *, bitrate: int = 1_000_000,
         master_id: int | None = None, reply_id_offset: int | None = None, timeout: float = 0.05) -> list[dict]:
    """The motors that answer among ``ids``: ``[{"id", "reply_id", "position", "error"}, ...]``.

    Each id is asked with exit-motor-mode, the one frame every MIT motor answers that moves nothing: a motor that
    answers is torque off afterwards."""
    row = vendor_row(vendor)
    if interface == "udp_multicast":
        channel = channel or LOOPBACK_GROUP
    ids = can_ids(ids)
    with MitBus(dict.fromkeys(ids, row), interface=interface, channel=channel, bitrate=bitrate,
                master_id=master_id, reply_id_offset=reply_id_offset, timeout=timeout) as bus:
        replies = bus.disable(ids)
        return [{"id": i, "reply_id": bus.reply_id(i), "position": replies[i].p, "error": row.describe(replies[i].err)}
                for i in ids if i in replies]
