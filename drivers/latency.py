"""A USB serial adapter's latency timer (Linux sysfs): the reply allowance it sets, and the advice when it is slow."""
from __future__ import annotations

import os


#: where Linux lists USB serial adapters; FTDI's (and some others') have a ``latency_timer`` file, in ms
USB_SERIAL_SYSFS = "/sys/bus/usb-serial/devices"


def _latency_timer_file(port: str, sysfs: str | None) -> str:
    """Where sysfs keeps the latency timer of the adapter behind ``port`` (a /dev/serial/by-id link resolves to its
    ttyUSB)."""
    return os.path.join(USB_SERIAL_SYSFS if sysfs is None else sysfs, os.path.basename(os.path.realpath(port)),
                        "latency_timer")


def usb_latency_timer_ms(port: str, sysfs: str | None = None) -> int | None:
    """The latency timer (ms) of the USB serial adapter behind ``port``, or None where the port has none (not a
    USB adapter, not Linux, a URL)."""
    if "://" in port:
        return None
    try:
        with open(_latency_timer_file(port, sysfs)) as f:
            return int(f.read().strip())
    except (OSError, ValueError):
        return None


def default_latency_ms(port: str, sysfs: str | None = None) -> float:
    """Reply allowance per transaction: simulators and ptys answer in well under a millisecond, USB adapters hold
    replies back for their latency timer (read from sysfs where it is there; FTDI's default is 16 ms)."""
    if "://" in port:
        return 2.0
    timer = usb_latency_timer_ms(port, sysfs)
    if timer is not None:
        # never under 4 ms: a host's USB scheduling jitters by a few ms under load, and a reply it was only late
        # for must not read as a missing servo (the SDK allows twice this plus 2 ms a packet)
        return float(max(timer, 4))
    if port.startswith("/dev/pts/"):  # a simulator in another thread or process: allow for it being scheduled late
        return 20.0
    return 16.0


def latency_notes(port: str, sysfs: str | None = None) -> list[str]:
    """What to tell a user about the port's latency timer: a timer above 1 ms holds back every reply that long
    (LeRobot and ROBOTIS both set it to 1), and the fix."""
    timer = usb_latency_timer_ms(port, sysfs)
    if timer is None or timer <= 1:
        return []
    return [f"{port}: the USB adapter's latency timer is {timer} ms, so each reply can wait up to {timer} ms and a "
            f"read + write cycle runs at most ~{1000 // (timer + 1)} Hz; set it to 1 ms: "
            f"echo 1 | sudo tee {_latency_timer_file(port, sysfs)} "
            "(or a udev rule: ATTR{latency_timer}=\"1\")"]
