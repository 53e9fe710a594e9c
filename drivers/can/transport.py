"""Opening a python-can bus by name (socketcan, slcan, gs_usb, pcan, virtual, udp_multicast, ...) with one-line errors.

python-can fails in many voices (ImportError deep inside a backend, OSError 19, CanInitializationError); a user
needs one line saying what to install or check. ``udp_multicast`` is kept on loopback: it exists here for simulated
motors in another process, and its default would send every frame onto the machine's network.
"""
from __future__ import annotations

import socket
import struct

import can
from can.interfaces import VALID_INTERFACES

from .errors import CanError

# The extras or drivers each interface needs, for the error line.
NEEDS = {
    "socketcan": "a SocketCAN interface (`ip link set can0 up type can bitrate 1000000`; Linux only)",
    "slcan": "pyserial and an slcan adapter on that serial port",
    "gs_usb": "`pip install gs_usb` (python-can[gs_usb]) and a candleLight/gs_usb adapter",
    "pcan": "PEAK's PCAN-Basic driver (libpcanbasic) and a PCAN adapter",
    "kvaser": "Kvaser's CANlib driver and adapter",
    "vector": "Vector's XL driver library",
    "udp_multicast": "`pip install python-can[multicast]` (msgpack)",
    "virtual": "nothing: it is built into python-can",
}
LOOPBACK_GROUP = "239.74.163.2"     # python-can's IPv4 default group (its default is IPv6, which lo lacks)


def interfaces() -> list[str]:
    return sorted(VALID_INTERFACES)


def open_can(interface: str, channel=None, bitrate: int | None = None, **options) -> can.BusABC:
    """A python-can bus; :class:`CanError` (one line) when the interface is unknown, its backend is missing or the
    channel does not exist. ``udp_multicast`` takes IPv4 groups only (default :data:`LOOPBACK_GROUP`) and stays on
    loopback."""
    interface = str(interface)
    if interface not in VALID_INTERFACES:
        raise CanError(f"unknown CAN interface {interface!r}; one of {', '.join(interfaces())}")
    kw = dict(options)
    if bitrate and interface not in ("virtual", "udp_multicast"):
        kw["bitrate"] = int(bitrate)
    if interface == "udp_multicast":
        channel = channel or LOOPBACK_GROUP
        kw.setdefault("fd", False)
    if channel is None and interface == "virtual":
        channel = "marionette"
    need = NEEDS.get(interface, f"the python-can backend for {interface!r}")
    where = f"CAN interface {interface!r}" + (f" channel {channel!r}" if channel is not None else "")
    try:
        bus = can.Bus(interface=interface, channel=channel, **kw)
    except (ImportError, ModuleNotFoundError) as e:
        raise CanError(f"{where}: its backend is not installed ({e.name or e}); install {need}") from None
    except (can.CanInterfaceNotImplementedError, NotImplementedError, NameError, AttributeError) as e:
        raise CanError(f"{where}: not available on this machine ({e}); needs {need}") from None
    except (can.CanError, OSError, ValueError, TypeError) as e:
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise CanError(f"{where} could not be opened: {msg}; check the channel exists and {need}") from None
    if interface == "udp_multicast":
        _keep_on_loopback(bus)
    return bus


def _keep_on_loopback(bus) -> None:
    """Send and listen on the loopback interface only (python-can joins the group on the default route)."""
    mc = bus._multicast
    sock = mc._socket
    if mc.ip_version != 4:
        bus.shutdown()
        raise CanError(f"udp_multicast group {mc.group}: IPv6 multicast does not run on loopback here; use an IPv4 "
                       f"group such as {LOOPBACK_GROUP}")
    try:
        # Linux hands a socket every group joined by any socket on its port unless told not to: other programs'
        # simulated buses on other groups would leak in.
        sock.setsockopt(socket.IPPROTO_IP, getattr(socket, "IP_MULTICAST_ALL", 49), 0)
        group = socket.inet_aton(mc.group)
        sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton("127.0.0.1"))
        sock.setsockopt(socket.IPPROTO_IP, socket.IP_DROP_MEMBERSHIP, group + struct.pack("@I", socket.INADDR_ANY))
        sock.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, group + socket.inet_aton("127.0.0.1"))
    except OSError as e:
        bus.shutdown()
        raise CanError(f"udp_multicast group {mc.group}: could not keep it on loopback ({e})") from None
