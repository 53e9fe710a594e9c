"""CANopen CiA 402 drives through the ``canopen`` package: power state machine, modes, PDOs, SYNC, heartbeat, EMCY.

    bus = Cia402Bus([1, 2], interface="socketcan", channel="can0", heartbeat_ms=100)
    bus.setup()                         # heartbeat, RPDO1 (controlword, target), TPDO1 (statusword, actual), start
    bus.enable(1, "cyclic_synchronous_position")      # walks the state machine to Operation Enabled
    bus.cycle({1: 12000, 2: -300})      # RPDO1 to each, one SYNC, TPDO1 back: {node: (statusword, counts)}
    bus.disable(1)                      # back to Switch On Disabled (no torque)

The state machine steps go over SDO (each confirmed by the statusword); the cyclic exchange over PDOs on SYNC.
Heartbeats are watched (:meth:`Cia402Bus.check_alive`); emergencies are kept per node and raised by
:meth:`Cia402Bus.raise_faults` as :class:`~drivers.can.errors.MotorFault` naming the node. Positions are counts.
"""
from __future__ import annotations

import threading
import time

import canopen

from . import cia402_od as ob
from .cia402_states import CONTROLWORD, FAULT_RESET, NEW_SET_POINT, TOWARD_DISABLED, TOWARD_ENABLED, state_of
from .errors import CanError, MotorFault, NoReply
from .transport import open_can


class Cia402Bus:
    def __init__(self, node_ids, *, interface: str = "virtual", channel=None, bitrate: int = 1_000_000,
                 eds: str | None = None, heartbeat_ms: int = 100, sdo_timeout: float = 0.3, pdo_timeout: float = 0.05,
                 bus=None):
        self.ids = [int(i) for i in node_ids]
        bad = [i for i in self.ids if not 1 <= i <= 127]
        if bad or not self.ids:
            raise CanError(f"CANopen node ids must be 1..127, got {bad[0] if bad else 'none'}")
        self.heartbeat_ms = int(heartbeat_ms)
        self.pdo_timeout = float(pdo_timeout)
        self.network = canopen.Network(bus if bus is not None else open_can(interface, channel, bitrate)).connect()
        self._own_bus = bus is None
        self.nodes: dict[int, canopen.RemoteNode] = {}
        self.emergencies: dict[int, list] = {i: [] for i in self.ids}
        self.heard: dict[int, float] = {}
        self.actual: dict[int, tuple[int, int]] = {}
        self._round = threading.Condition()
        for i in self.ids:
            node = canopen.RemoteNode(i, eds or ob.cia402_dictionary(i))
            node.sdo.RESPONSE_TIMEOUT = sdo_timeout
            node.sdo.MAX_RETRIES = 1
            self.network.add_node(node)
            node.emcy.add_callback(lambda err, i=i: self.emergencies[i].append(err))
            node.nmt.add_heartbeat_callback(lambda state, i=i: self.heard.__setitem__(i, time.monotonic()))
            self.nodes[i] = node
        self._setup_at = None

    # -- SDO with one-line errors
    def _sdo(self, i: int, index: int, value=None):
        try:
            var = self.nodes[i].sdo[index]
            if value is None:
                return var.raw
            var.raw = value
        except canopen.SdoCommunicationError as e:
            raise NoReply(f"CANopen node {i}: no SDO answer for 0x{index:04X} ({e}); check power, node id, "
                          f"bitrate") from None
        except canopen.SdoAbortedError as e:
            raise CanError(f"CANopen node {i}: 0x{index:04X} refused ({e})") from None

    def setup(self) -> None:
        """Heartbeat, PDO mapping (RPDO1: controlword + target position; TPDO1: statusword + position actual, both
        on every SYNC), then NMT Operational."""
        for i, node in self.nodes.items():
            node.nmt.state = "PRE-OPERATIONAL"
            self._sdo(i, ob.HEARTBEAT_TIME, self.heartbeat_ms)
            try:
                node.rpdo.read()
                node.tpdo.read()
                rx, tx = node.rpdo[1], node.tpdo[1]
                rx.clear()
                rx.add_variable(ob.CONTROLWORD)
                rx.add_variable(ob.TARGET_POSITION)
                rx.cob_id, rx.trans_type, rx.enabled = 0x200 + i, 1, True
                tx.clear()
                tx.add_variable(ob.STATUSWORD)
                tx.add_variable(ob.POSITION_ACTUAL)
                tx.cob_id, tx.trans_type, tx.enabled = 0x180 + i, 1, True
                rx.save()
                tx.save()
            except (canopen.SdoCommunicationError, canopen.SdoAbortedError) as e:
                raise CanError(f"CANopen node {i}: PDO mapping failed ({e})") from None
            tx.add_callback(lambda m, i=i: self._on_tpdo(i, m))
            node.nmt.state = "OPERATIONAL"
            # NMT is unconfirmed; the drive handles frames in order, so one SDO answer means it has taken it.
            self._sdo(i, ob.STATUSWORD)
        self._setup_at = time.monotonic()

    def _on_tpdo(self, i: int, pdo_map) -> None:
        with self._round:
            self.actual[i] = (int(pdo_map[ob.STATUSWORD].raw), int(pdo_map[ob.POSITION_ACTUAL].raw))
            self._round.notify_all()

    # -- the state machine
    def state(self, i: int) -> str:
        return state_of(self._sdo(i, ob.STATUSWORD))

    def _walk(self, i: int, steps: dict, goal: str) -> None:
        for _ in range(len(steps) + 2):
            state = self.state(i)
            if state == goal:
                return
            if state == "FAULT":
                self.raise_faults([i])
                raise MotorFault(f"CANopen node {i}: in FAULT (error code 0x{self._sdo(i, ob.ERROR_CODE):04X}); "
                                 f"reset it first")
            if state not in steps:
                break
            self._sdo(i, ob.CONTROLWORD, CONTROLWORD[steps[state]])
        raise CanError(f"CANopen node {i}: did not reach {goal} (stuck in {self.state(i)})")

    def enable(self, i: int, mode: str = "cyclic_synchronous_position") -> None:
        """Operation Enabled in ``mode`` (profile_position | cyclic_synchronous_position), holding where it is."""
        if mode not in ob.MODES:
            raise CanError(f"unknown CiA 402 mode {mode!r}; one of {', '.join(ob.MODES)}")
        self._sdo(i, ob.MODE, ob.MODES[mode])
        self._sdo(i, ob.TARGET_POSITION, int(self._sdo(i, ob.POSITION_ACTUAL)))
        self._walk(i, TOWARD_ENABLED, "OPERATION ENABLED")

    def disable(self, i: int) -> None:
        """Back to Switch On Disabled: no torque (a drive in FAULT has none either, and stays there)."""
        if self.state(i) != "FAULT":
            self._walk(i, TOWARD_DISABLED, "SWITCH ON DISABLED")

    def fault_reset(self, i: int) -> None:
        """Clear a fault (the rising edge of controlword bit 7); the node is then Switch On Disabled."""
        self._sdo(i, ob.CONTROLWORD, 0)
        self._sdo(i, ob.CONTROLWORD, FAULT_RESET)
        self._sdo(i, ob.CONTROLWORD, 0)
        self.emergencies[i].clear()
        if self.state(i) != "SWITCH ON DISABLED":
            raise MotorFault(f"CANopen node {i}: fault reset refused (still {self.state(i)}); the cause is still there")

    # -- motion
    def move(self, i: int, counts: int, velocity: int | None = None) -> None:
        """Profile position: a new set-point, travelled at ``velocity`` counts/s (the drive's profile otherwise)."""
        if velocity:
            self._sdo(i, ob.PROFILE_VELOCITY, int(velocity))
        self._sdo(i, ob.TARGET_POSITION, int(counts))
        self._sdo(i, ob.CONTROLWORD, CONTROLWORD["enable operation"] | NEW_SET_POINT)
        self._sdo(i, ob.CONTROLWORD, CONTROLWORD["enable operation"])

    def position(self, i: int) -> int:
        return int(self._sdo(i, ob.POSITION_ACTUAL))

    def cycle(self, targets: dict[int, int], controlword: int = CONTROLWORD["enable operation"]) -> dict:
        """Cyclic synchronous position: RPDO1 (controlword, target) to each node, one SYNC, then each TPDO1.
        Returns {node: (statusword, position counts)} of the nodes that answered this SYNC."""
        for i, counts in targets.items():
            rx = self.nodes[i].rpdo[1]
            rx[ob.CONTROLWORD].raw = controlword
            rx[ob.TARGET_POSITION].raw = int(counts)
            rx.transmit()
        with self._round:
            self.actual = {}
            self.network.sync.transmit()
            deadline = time.monotonic() + self.pdo_timeout
            while set(targets) - set(self.actual) and time.monotonic() < deadline:
                self._round.wait(deadline - time.monotonic())
            return dict(self.actual)

    # -- watching
    def check_alive(self) -> None:
        """Raise :class:`NoReply` naming nodes whose heartbeat is late (3 periods; 5 after set-up)."""
        if not self.heartbeat_ms or self._setup_at is None:
            return
        now, period = time.monotonic(), self.heartbeat_ms / 1000.0
        late = [i for i in self.ids if now - self.heard.get(i, self._setup_at - 2 * period) > 3 * period]
        if late:
            raise NoReply(f"CANopen node{'s' if len(late) > 1 else ''} {', '.join(map(str, late))}: no heartbeat "
                          f"for more than {3 * self.heartbeat_ms} ms; check power and wiring")

    def raise_faults(self, ids=None) -> None:
        """Raise :class:`MotorFault` for the first node with an emergency received."""
        for i in self.ids if ids is None else ids:
            errs = [e for e in self.emergencies[i] if e.code]
            if errs:
                e = errs[-1]
                raise MotorFault(f"CANopen node {i}: emergency 0x{e.code:04X} ({e.get_desc() or 'vendor specific'}),"
                                 f" error register 0x{e.register:02X}")

    def close(self) -> None:
        try:
            self.network.sync.stop()
        finally:
            if self._own_bus:
                self.network.disconnect()
            else:
                self.network.notifier.stop()
