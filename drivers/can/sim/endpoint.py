"""Simulated MIT-mode motors answering on a python-can bus (``virtual`` in one process, ``udp_multicast`` across).

A thread reads the bus, hands each frame on a motor's ID to that :class:`~.motor.SimMotor` and sends its reply on the
reply ID (``id + reply_id_offset``, or one shared ``master_id``). Faults as real buses show them: replies dropped or
corrupted at random (:class:`drivers.sim.faults.Faults`, the serial simulator's, reused), a burst of error frames
(:meth:`bus_errors`), a motor that goes silent (:meth:`silence`).

    with SimMitBus("virtual", "legs", "damiao-dm4310", range(1, 13), clock=clock):
        ...   # a MitBus on ("virtual", "legs") now talks to twelve motors
"""
from __future__ import annotations

import threading
import time

import can

from ...sim.faults import Faults
from ..transport import open_can
from ..vendors import vendor as vendor_row
from .motor import SimMotor


class SimMitBus:
    def __init__(self, interface: str = "virtual", channel=None, vendor="damiao-dm4310", ids=(1,), *,
                 clock=time.monotonic, master_id: int | None = None, reply_id_offset: int | None = None,
                 faults: Faults | str | None = None, positions: dict | None = None, load_inertia: float = 0.0,
                 bus: can.BusABC | None = None):
        ids = [int(i) for i in ids]
        # one model for every motor, or {id: model} for a bus that mixes them
        per_id = vendor if isinstance(vendor, dict) else dict.fromkeys(ids, vendor)
        rows = {int(i): vendor_row(v) if isinstance(v, str) else v for i, v in per_id.items()}
        self.vendor = rows[ids[0]]
        self.clock = clock
        self.master_id = master_id
        self.reply_id_offset = self.vendor.reply_id_offset if reply_id_offset is None else int(reply_id_offset)
        positions = positions or {}
        self.motors = {i: SimMotor(i, rows[i], clock, position=float(positions.get(i, 0.0)),
                                   load_inertia=load_inertia) for i in ids}
        self.faults = faults if isinstance(faults, Faults) else Faults.parse(faults or "")
        self.silent: set[int] = set()
        self.stats = {"frames": 0, "replies": 0, "dropped": 0, "corrupted": 0, "bus_errors": 0}
        self.bus = bus or open_can(interface, channel)
        self.channel = getattr(self.bus, "channel_info", channel)
        self._own_bus = bus is None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def reply_id(self, motor_id: int) -> int:
        return self.master_id if self.master_id is not None else motor_id + self.reply_id_offset

    # -- faults
    def silence(self, motor_id: int, silent: bool = True) -> None:
        """The motor stops answering (and, having lost power, stops driving its joint)."""
        if silent:
            self.silent.add(motor_id)
            self.motors[motor_id].enabled = False
        else:
            self.silent.discard(motor_id)

    def bus_errors(self, n: int) -> None:
        """Put ``n`` error frames on the bus, as a noisy cable or a missing terminator does."""
        for _ in range(n):
            self.bus.send(can.Message(is_error_frame=True, arbitration_id=0, data=b"\0" * 8, is_extended_id=False))
            self.stats["bus_errors"] += 1

    # -- serving
    def handle(self, msg: can.Message) -> None:
        if msg.is_error_frame or msg.is_remote_frame or msg.is_extended_id:
            return
        motor = self.motors.get(msg.arbitration_id)
        if motor is None or msg.arbitration_id in self.silent:
            return
        with self._lock:
            self.stats["frames"] += 1
            data = motor.handle(msg.data)
        if data is None:
            return
        fate, data = self.faults.apply(data)
        if fate == "drop":
            self.stats["dropped"] += 1
            return
        if fate == "corrupt":
            self.stats["corrupted"] += 1
        self.stats["replies"] += 1
        self.bus.send(can.Message(arbitration_id=self.reply_id(motor.id), data=data, is_extended_id=False))

    def step(self) -> None:
        """Advance every motor to the clock's present time (motors also advance on each frame they receive)."""
        with self._lock:
            for m in self.motors.values():
                m.step()

    def serve(self, stop: threading.Event | None = None, poll: float = 0.05) -> None:
        """Answer frames until ``stop`` (or :meth:`stop`) is set."""
        stop = stop or self._stop
        while not stop.is_set() and not self._stop.is_set():
            msg = self.bus.recv(poll)
            if msg is not None:
                self.handle(msg)

    def start(self) -> "SimMitBus":
        self._thread = threading.Thread(target=self.serve, name="sim-mit-can", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None

    def close(self) -> None:
        self.stop()
        if self._own_bus:
            self.bus.shutdown()

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.close()
        return False
