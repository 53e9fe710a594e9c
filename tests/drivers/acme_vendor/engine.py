"""The simulated A-series servo: the 1.0-style frame engine with Acme's instruction numbers and codec."""
from __future__ import annotations

from drivers.sim.feetech import FeetechEngine

from . import codec


class AcmeEngine(FeetechEngine):
    codec = codec
    # no registered write / action on Acme servos: -1 never matches an instruction byte
    instructions = {"ping": codec.PING, "read": codec.READ, "write": codec.WRITE, "reg_write": -1, "action": -1,
                    "sync_read": codec.SYNC_READ, "sync_write": codec.SYNC_WRITE}

    def _other(self, s, inst, p):
        return self.bad_instruction(s), b"", None   # anything else: silence
