"""The small servo-bus interface, the port it runs on, and :func:`open_bus` (by device path, pty path or URL).

A :class:`Bus` speaks in register values (raw counts, signed where the register is signed); radians live one level
up in :mod:`drivers.motors`. Every transaction holds the bus lock, because neither vendor SDK is thread-safe.

    >>> bus = open_bus("sim://dynamixel2?model=xl430-w250&ids=1-20", "dynamixel2")   # or "/dev/ttyUSB0"
    >>> bus.sync_read(range(1, 21), "Present_Position")                               # (20,) int64 ticks
"""
from __future__ import annotations

import difflib
import errno
import os
import select
import threading
from abc import ABC, abstractmethod
from typing import Iterable, Sequence
from urllib.parse import urlsplit

import numpy as np
import serial

try:
    import termios
except ImportError:   # not POSIX: ports go through pyserial for everything
    termios = None

from .errors import BusError
from .models import FAMILIES, Family, Reg, UnknownModelError, model_by_number

PROTOCOL_FAMILY = {"dynamixel2": "x", "dynamixel1": "ax", "feetech-sts": "sts", "feetech-scs": "scs"}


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


# ---- the port ---------------------------------------------------------------------------------------------------

def open_serial(port: str, baud: int) -> serial.SerialBase:
    """pyserial port for a device/pty path or a URL (``sim://``, ``socket://``, ``loop://``); errors say what to check."""
    try:
        if "://" in port:
            if port.startswith("sim://"):
                import drivers.sim  # noqa: F401  registers the sim:// pyserial handler (in-process simulated bus)
            return serial.serial_for_url(port, baudrate=baud, timeout=0)
        # exclusive: a second program on the same adapter garbles both conversations; refuse it up front
        return serial.Serial(port=port, baudrate=baud, bytesize=serial.EIGHTBITS, timeout=0, exclusive=True)
    except serial.SerialException as e:
        raise port_error(port, e) from None
    except ValueError as e:
        if "://" in port:
            raise PortError(f"cannot open bus URL {port!r}: {e}") from None
        raise PortError(f"cannot open {port} at {baud} baud: {e}") from None
    except OSError as e:
        raise port_error(port, e) from None


def port_error(port: str, e: Exception) -> PortError:
    code = getattr(e, "errno", None)
    text = str(e)
    if code == errno.ENOENT or "No such file" in text:
        return PortError(f"no such port {port}: is the adapter plugged in? (ls /dev/ttyUSB* /dev/ttyACM*)")
    if code in (errno.EACCES, errno.EPERM) or "Permission denied" in text:
        return PortError(f"no permission to open {port}: add yourself to the 'dialout' group "
                         "(sudo usermod -aG dialout $USER, then log in again)")
    if code in (errno.EBUSY, errno.EAGAIN) or "exclusively lock" in text or "busy" in text.lower():
        return PortError(f"port {port} is busy: another program (another marionette, LeRobot, Dynamixel Wizard) "
                         "has it open; close that first")
    if code == errno.EIO:
        return PortError(f"lost {port} (I/O error): the adapter was unplugged or the simulator stopped")
    return PortError(f"cannot open {port}: {text}")


def sdk_port_class(base: type) -> type:
    """A subclass of an SDK ``PortHandler`` that opens URLs, clears its input for real, and waits without spinning.

    On a serial device or pty it reads and writes the descriptor itself: pyserial spends two or three system calls
    and a timeout object on every read and write (select, then read; write, then select for writability), which
    on a bus cycle of a few hundred microseconds is a visible share.
    """

    class Port(base):
        latency_ms = 16.0  # the FTDI default latency timer; the SDK allows twice this for every reply

        def setupPort(self, cflag_baud):
            if self.is_open:
                self.closePort()
            self.ser = open_serial(self.port_name, self.baudrate)
            self.is_open = True
            self.ser.reset_input_buffer()
            self.tx_time_per_byte = (1000.0 / self.baudrate) * 10.0
            self._fd = None  # in-process URL ports have no descriptor; their replies are ready at once
            if termios is not None and isinstance(self.ser, serial.Serial):
                self._fd = self.ser.fileno()
                os.set_blocking(self._fd, False)   # as pyserial opens it; reads below rely on it
            return True

        def clearPort(self):
            # scservo_sdk's clearPort() only flushes output, so a late reply to the last instruction would be
            # read as the answer to this one; drop whatever is waiting instead.
            if self._fd is None:
                self.ser.reset_input_buffer()
            else:
                termios.tcflush(self._fd, termios.TCIFLUSH)   # what pyserial's reset_input_buffer does

        def setPacketTimeout(self, packet_length):
            self.packet_start_time = self.getCurrentTime()
            self.packet_timeout = self.tx_time_per_byte * packet_length + self.latency_ms * 2.0 + 2.0

        def readPort(self, length):
            # The SDKs poll readPort with timeout=0 in a tight loop (100 % of a core while waiting). Sleeping in
            # select until bytes arrive or the packet deadline passes gives the same answer without the spin.
            fd = self._fd
            if fd is None:
                return self.ser.read(length)
            try:
                data = os.read(fd, length)   # pyserial sets VMIN = VTIME = 0: b"" when nothing has arrived
            except BlockingIOError:
                data = b""
            if data or not length:
                return data
            left = (self.packet_timeout - self.getTimeSinceStart()) / 1000.0
            if left <= 0 or not select.select([fd], [], [], min(left, 0.05))[0]:
                return b""
            try:
                data = os.read(fd, length)
            except BlockingIOError:
                return b""
            if not data:
                # what pyserial says too: a tty that select calls readable but that gives nothing has gone away
                raise serial.SerialException("device reports readiness to read but returned no data "
                                             "(device disconnected or multiple access on port?)")
            return data

        def writePort(self, packet):
            fd = self._fd
            if fd is None:
                return self.ser.write(packet)
            data = packet if isinstance(packet, bytes) else bytes(packet)
            done = 0
            while True:
                try:
                    done += os.write(fd, data[done:] if done else data)
                except BlockingIOError:
                    pass
                if done >= len(data):
                    return done
                # the output buffer is full (a slow adapter): wait for room, as pyserial does
                if not select.select([], [fd], [], 1.0)[1]:
                    raise serial.SerialTimeoutException(f"write to {self.port_name} timed out")

    Port.__name__ = f"Url{base.__module__.split('.')[0]}PortHandler"
    return Port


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


# ---- values <-> bytes (batch) -------------------------------------------------------------------------------------

_VIEW = {(1, "little"): "u1", (2, "little"): "<u2", (4, "little"): "<u4", (1, "big"): "u1", (2, "big"): ">u2",
         (4, "big"): ">u4"}


def decode(raw: np.ndarray, size: int, signed: tuple[str, int] | None, byteorder: str) -> np.ndarray:
    """(..., size) uint8 register bytes -> (...,) int64 values."""
    raw = np.ascontiguousarray(raw, dtype=np.uint8)
    if signed and signed[0] == "twos" and signed[1] == 8 * size:  # the signed view is the decoding
        return raw.view(_VIEW[size, byteorder].replace("u", "i"))[..., 0].astype(np.int64)
    v = raw.view(_VIEW[size, byteorder])[..., 0].astype(np.int64)
    if signed:
        kind, bits = signed
        if kind == "twos":
            top = 1 << (8 * size)
            v = np.where(v >= top >> 1, v - top, v)
        else:
            mask = (1 << bits) - 1
            v = np.where(v & (1 << bits), -(v & mask), v & mask)
    return v


def counts(values, n: int, size: int, signed: tuple[str, int] | None, what: str) -> list[int]:
    """N register counts (ints) from ``values`` (a scalar is repeated); a value that does not fit the register is
    refused, not truncated, and so is a fraction."""
    v = np.asarray(values)
    if v.shape != (n,):
        try:
            v = np.broadcast_to(v, (n,))
        except ValueError:
            raise BusError(f"{what}: {v.size} values for {n} servos") from None
    kind = v.dtype.kind
    if kind == "f":
        if not np.all(np.isfinite(v)) or np.any(v != np.rint(v)):
            raise BusError(f"{what}: register values are whole counts, got {values!r}")
    if kind not in "iu":
        v = v.astype(np.int64)
    out = v.tolist()   # Python ints: the checks and the packing below are cheaper on a list than on an array
    if signed:
        kind, bits = signed
        lo, hi = (-(1 << (8 * size - 1)), (1 << (8 * size - 1)) - 1) if kind == "twos" else (-(1 << bits) + 1,
                                                                                            (1 << bits) - 1)
    else:
        lo, hi = 0, (1 << (8 * size)) - 1
    if min(out) < lo or max(out) > hi:
        bad = next(x for x in out if not lo <= x <= hi)
        raise BusError(f"{what}: value {bad} is outside {lo}..{hi}")
    return out


def pack(v, size: int, signed: tuple[str, int] | None, byteorder: str) -> np.ndarray:
    """Counts that fit the register (see :func:`counts`) -> (N, size) uint8 register bytes."""
    v = np.asarray(v, dtype=np.int64)
    if signed and signed[0] == "sign" and v.min() < 0:
        v = np.where(v < 0, (-v) | (1 << signed[1]), v)
    v = v & ((1 << (8 * size)) - 1)
    return v.astype(_VIEW[size, byteorder]).view(np.uint8).reshape(-1, size)


def encode(values, size: int, signed: tuple[str, int] | None, byteorder: str, what: str) -> np.ndarray:
    """(N,) integer values -> (N, size) uint8 register bytes; a value that does not fit is refused, not truncated."""
    v = np.asarray(values).reshape(-1)
    return pack(counts(v, v.size, size, signed, what), size, signed, byteorder)


def value_format(size: int, signed: tuple[str, int] | None, byteorder: str) -> str | None:
    """The :mod:`struct` code that packs a register's value as its bytes, or None where it takes more
    (sign-magnitude, or a two's complement narrower than the register)."""
    code = {1: "b", 2: "h", 4: "i"}.get(size)
    if code is None:
        return None
    if signed is None:
        code = code.upper()
    elif not (signed[0] == "twos" and signed[1] == 8 * size):
        return None
    return ("<" if byteorder == "little" else ">") + code


def value_dtype(size: int, signed: tuple[str, int] | None, byteorder: str) -> str | None:
    """The numpy dtype that reads a register's bytes as its value, or None where it takes more (sign-magnitude,
    or a two's complement narrower than the register)."""
    if size not in (1, 2, 4):
        return None
    if signed is None:
        kind = "u"
    elif signed[0] == "twos" and signed[1] == 8 * size:
        kind = "i"
    else:
        return None
    return f"{'<' if byteorder == 'little' else '>'}{kind}{size}"


# ---- the interface ---------------------------------------------------------------------------------------------

class Bus(ABC):
    """Servos of one protocol on one port. Values are raw register counts; ids are 0..252."""

    protocol: str = ""

    def __init__(self, port: str, baud: int):
        self.port, self.baud = port, int(baud)
        self.family: Family = FAMILIES[PROTOCOL_FAMILY[self.protocol]]
        self.lock = threading.RLock()
        self.closed = False
        self.scan_problems: list[str] = []
        self.notes: list[str] = []     # advice about the port (a slow USB latency timer), for the user to see
        self._last_ids: tuple = (None, None)
        self.alarms: dict[int, int] = {}  # id -> alarm bits of its last status packet

    # -- registers
    def reg(self, register: str | Reg) -> tuple[str, Reg]:
        if isinstance(register, Reg):
            return f"address {register.addr}", register
        try:
            return register, self.family.table[register]
        except KeyError:
            near = [k for k in self.family.table if register.lower().replace("-", "_") in k.lower()]
            near = near or difflib.get_close_matches(register, list(self.family.table), n=3)  # typos too
            hint = f" (did you mean {', '.join(near[:3])}?)" if near else ""
            raise BusError(f"{self.protocol} servos have no register {register!r}{hint}") from None

    def _signed(self, name: str):
        return self.family.signed.get(name)

    def alarm_text(self, id: int, bits: int) -> str:
        """What a servo's alarm bits mean (X series: read from Hardware_Error_Status, the status byte only flags it)."""
        if "Hardware_Error_Status" in self.family.table:
            bits = self.read(id, "Hardware_Error_Status")
        names = [k for k, b in self.family.hw_errors.items() if bits & b]
        return ", ".join(names) if names else f"alarm bits {bits:#x}"

    def describe(self, model_number: int) -> str:
        try:
            return model_by_number(self.protocol, model_number).name
        except UnknownModelError:
            return f"unknown-{model_number}"

    # -- what every bus does
    @abstractmethod
    def ping(self, id: int) -> int | None:
        """Model number of servo ``id``, or None when nothing answers."""

    def scan(self, ids: Iterable[int] = range(0, 253)) -> list[dict]:
        """``[{"id", "model", "model_number"}]`` of every servo that answers, in id order.

        An ID whose replies come back garbled (two servos sharing it, most often) does not stop the scan: it is
        left out of the list and its error kept in :attr:`scan_problems`.
        """
        found, self.scan_problems = [], []
        for i in ids:
            try:
                n = self.ping(int(i))
            except NoReply as e:
                self.scan_problems.append(str(e))
                continue
            if n is not None:
                found.append({"id": int(i), "model": self.describe(n), "model_number": int(n)})
        return found

    @abstractmethod
    def read_bytes(self, id: int, addr: int, size: int) -> bytes: ...

    @abstractmethod
    def write_bytes(self, id: int, addr: int, data: bytes) -> None: ...

    @abstractmethod
    def sync_read_bytes(self, ids: Sequence[int], addr: int, size: int) -> np.ndarray:
        """(N, size) uint8; raises :class:`NoReply` naming every silent id (``partial``: id -> bytes of the rest)."""

    @abstractmethod
    def sync_write_bytes(self, ids: Sequence[int], addr: int, data: np.ndarray) -> None: ...

    def read(self, id: int, register: str | Reg) -> int:
        name, r = self.reg(register)
        return int(decode(np.frombuffer(self.read_bytes(id, r.addr, r.size), np.uint8), r.size, self._signed(name),
                          self.family.byteorder))

    def write(self, id: int, register: str | Reg, value: int) -> None:
        name, r = self.reg(register)
        if r.access == "R":
            raise BusError(f"{name} is read-only")
        data = encode([value], r.size, self._signed(name), self.family.byteorder, f"{name} of ID {id}")
        self.write_bytes(id, r.addr, data[0].tobytes())

    def sync_read(self, ids: Sequence[int], register: str | Reg) -> np.ndarray:
        """(N,) int64 values of ``register`` from each of ``ids`` in one transaction (where the protocol has one)."""
        name, r = self.reg(register)
        ids = self._ids(ids)
        try:
            return self.sync_read_values(ids, name, r)
        except NoReply as e:
            part = {i: int(decode(np.frombuffer(b, np.uint8), r.size, self._signed(name), self.family.byteorder))
                    for i, b in e.partial.items()}
            raise NoReply(str(e), e.ids, part) from None

    def sync_read_values(self, ids: list[int], name: str, r: Reg) -> np.ndarray:
        """(N,) int64 values; a protocol with a faster way than bytes then :func:`decode` overrides this."""
        return decode(self.sync_read_bytes(ids, r.addr, r.size), r.size, self._signed(name), self.family.byteorder)

    def sync_write(self, ids: Sequence[int], register: str | Reg, values) -> None:
        name, r = self.reg(register)
        if r.access == "R":
            raise BusError(f"{name} is read-only")
        ids = self._ids(ids)
        self.sync_write_values(ids, name, r, counts(values, len(ids), r.size, self._signed(name), name))

    def sync_write_values(self, ids: list[int], name: str, r: Reg, v: list[int]) -> None:
        """Write N counts already checked to fit ``r``; a protocol with a faster way overrides this."""
        self.sync_write_bytes(ids, r.addr, pack(v, r.size, self._signed(name), self.family.byteorder))

    def bulk_read(self, items: Sequence[tuple[int, str | Reg]]) -> list[int]:
        """Values of a different register per servo; one transaction where the protocol has Bulk Read."""
        return [self.read(i, reg) for i, reg in items]

    def torque(self, ids: Sequence[int], on: bool = True) -> None:
        self.sync_write(ids, "Torque_Enable", 1 if on else 0)

    def close(self) -> None:
        self.closed = True

    def _ids(self, ids) -> list[int]:
        if ids is self._last_ids[0]:  # a control loop passes the same list every cycle: checked once
            return self._last_ids[1]
        given = ids
        ids = [int(i) for i in ids]
        if len(set(ids)) != len(ids):
            dup = sorted({i for i in ids if ids.count(i) > 1})
            raise BusError(f"ID {dup[0]} is listed twice in one group transaction")
        bad = [i for i in ids if not 0 <= i <= 252]
        if bad:
            raise BusError(f"servo IDs are 0..252, got {bad[0]}")
        if not ids:
            raise BusError("a group transaction needs at least one ID")
        if isinstance(given, tuple):  # immutable: safe to remember by identity
            self._last_ids = (given, ids)
        return ids

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        return f"<{type(self).__name__} {self.port} {self.baud} baud>"


def open_bus(port: str, protocol: str, baud: int = 1_000_000, *, latency_ms: float | None = None) -> Bus:
    """A bus on a device path (``/dev/ttyUSB0``), a pty path, or a URL (``sim://dynamixel2?...``)."""
    if protocol not in PROTOCOL_FAMILY:
        raise BusError(f"unknown protocol {protocol!r}; one of {', '.join(PROTOCOL_FAMILY)}")
    if "://" in port and not urlsplit(port).scheme:
        raise BusError(f"bad bus URL {port!r}")
    if protocol.startswith("dynamixel"):
        from .dynamixel import Dynamixel1Bus, Dynamixel2Bus
        cls = Dynamixel2Bus if protocol == "dynamixel2" else Dynamixel1Bus
    else:
        from .feetech import FeetechBus, ScsBus
        cls = FeetechBus if protocol == "feetech-sts" else ScsBus
    bus = cls(port, baud, latency_ms=default_latency_ms(port) if latency_ms is None else latency_ms)
    bus.notes = latency_notes(port)
    return bus
