"""An Acme bus straight on pyserial (Acme ships no SDK): the :class:`drivers.bus.Bus` interface over its codec."""
from __future__ import annotations

import time
from typing import Sequence

import numpy as np
import serial

from drivers.bus import Bus
from drivers.codec import ProtocolError
from drivers.errors import BusError, NoReply
from drivers.port import open_serial, port_error

from . import codec


class AcmeBus(Bus):
    protocol = "acme"

    def __init__(self, port: str, baud: int, *, latency_ms: float = 16.0):
        super().__init__(port, baud)
        # the reply allowance the vendor SDKs use: twice the adapter's latency timer and 2 ms
        self.reply_s = (2.0 * latency_ms + 2.0) / 1000.0
        self.ser = open_serial(port, self.baud)
        self.ser.timeout = min(self.reply_s, 0.005)   # each read waits this long at most; _replies keeps the deadline

    def _send(self, packet: bytes) -> None:
        if self.closed:
            raise BusError(f"bus on {self.port} is closed")
        try:
            self.ser.reset_input_buffer()
            self.ser.write(packet)
        except (serial.SerialException, OSError) as e:
            raise port_error(self.port, e) from None

    def _replies(self, ids: Sequence[int]) -> dict[int, tuple[int, bytes]]:
        """id -> (error byte, params) of the status packets from ``ids`` that arrive within the allowance."""
        got: dict[int, tuple[int, bytes]] = {}
        buf = b""
        deadline = time.monotonic() + self.reply_s * max(1, len(ids))
        while len(got) < len(ids):
            if time.monotonic() > deadline:
                break
            buf += self.ser.read(max(1, self.ser.in_waiting))
            frames, used, _ = codec.split(buf)
            buf = buf[used:]
            for f in frames:
                try:
                    st = codec.decode_status(f)
                except ProtocolError:
                    continue
                if st.id in ids:
                    got[st.id] = (st.error, st.params)
        for i, (error, _) in got.items():
            if error:
                self.alarms[i] = error
            else:
                self.alarms.pop(i, None)
        return got

    def _ask(self, id: int, instruction: int, params: bytes, what: str) -> bytes:
        with self.lock:
            self._send(codec.encode_instruction(id, instruction, params))
            got = self._replies([id])
        if id not in got:
            raise NoReply(f"no status packet from ID {id} ({what}) on {self.port}", [id])
        return got[id][1]

    def ping(self, id: int) -> int | None:
        try:
            self._ask(id, codec.PING, b"", "ping")
        except NoReply:
            return None
        return self.read(id, "Model_Number")

    def read_bytes(self, id: int, addr: int, size: int) -> bytes:
        return self._ask(id, codec.READ, bytes((addr, size)), f"read of address {addr}")

    def write_bytes(self, id: int, addr: int, data: bytes) -> None:
        self._ask(id, codec.WRITE, bytes((addr,)) + bytes(data), f"write of address {addr}")

    def sync_read_bytes(self, ids: Sequence[int], addr: int, size: int) -> np.ndarray:
        with self.lock:
            self._send(codec.encode_instruction(codec.BROADCAST_ID, codec.SYNC_READ, bytes((addr, size, *ids))))
            got = {i: p for i, (_, p) in self._replies(list(ids)).items()}
        missing = [i for i in ids if i not in got]
        if missing:
            raise NoReply(f"no status packet from IDs {missing} in the sync read on {self.port}", missing, got)
        return np.frombuffer(b"".join(got[i] for i in ids), np.uint8).reshape(len(ids), size)

    def sync_write_bytes(self, ids: Sequence[int], addr: int, data: np.ndarray) -> None:
        body = b"".join(bytes((i,)) + row.tobytes() for i, row in zip(ids, data))
        with self.lock:
            self._send(codec.encode_instruction(codec.BROADCAST_ID, codec.SYNC_WRITE,
                                                bytes((addr, data.shape[1])) + body))

    def close(self) -> None:
        with self.lock:
            if not self.closed:
                self.ser.close()
            self.closed = True
