"""`marionette sim can` and `marionette scan --can-interface ...`: MIT-mode CAN motors from the shell.

`sim can` is registered by :mod:`.sim` and `scan --can-interface` calls :func:`scan_can` from :mod:`.serial`. The work
is :func:`drivers.can.tools.serve` and :func:`drivers.can.tools.scan`; this module only parses options and prints.
"""
from __future__ import annotations

import json
import sys
from typing import Optional

import typer

__all__ = ["sim_can", "scan_can"]


def sim_can(
    interface: str = typer.Option("udp_multicast", "--interface", help="python-can interface (udp_multicast crosses "
                                                                       "processes on loopback; virtual stays in one)"),
    channel: Optional[str] = typer.Option(None, "--channel", help="channel (udp_multicast: a multicast group)"),
    vendor: str = typer.Option("damiao-dm4310", "--vendor", help="motor model, e.g. damiao-dm4310, cubemars-ak80-9"),
    ids: str = typer.Option("1", "--ids", help="CAN ids, e.g. 1-12 or 1,3,5-7"),
    master_id: Optional[int] = typer.Option(None, "--master-id", help="one reply id for all (default: id + offset)"),
    fault: str = typer.Option("", "--fault", help="e.g. drop=0.01,corrupt=0.001,seed=1"),
) -> None:
    """Serve simulated MIT-mode motors until SIGINT or SIGTERM; the first line of output is JSON."""
    from drivers.can.tools import serve   # python-can only for the commands that need it

    raise typer.Exit(serve(interface, channel, vendor, ids, master_id=master_id, faults=fault))


def scan_can(
    can_interface: str = typer.Option(..., "--can-interface", help="python-can interface: socketcan, slcan, ..."),
    can_channel: Optional[str] = typer.Option(None, "--can-channel", help="e.g. can0"),
    vendor: str = typer.Option("damiao-dm4310", "--vendor", help="motor model"),
    ids: str = typer.Option("1-16", "--ids", help="CAN ids to ask"),
    as_json: bool = typer.Option(False, "--json", help="print a JSON list"),
) -> None:
    """Which MIT-mode motors answer (each is asked with exit-motor-mode, so they are torque off afterwards)."""
    from drivers.can.tools import scan

    found = scan(can_interface, can_channel, vendor, ids)
    if as_json:
        print(json.dumps(found))
    else:
        for row in found:
            print(f"id {row['id']:>4}  reply {row['reply_id']:#05x}  {row['position']:+.4f} rad  {row['error']}")
        if not found:
            print("no motor answered", file=sys.stderr)
