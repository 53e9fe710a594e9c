"""Fault injection for a simulated bus: what goes wrong on real wires, on demand and reproducibly.

Per reply: ``drop`` (probability the reply never comes), ``corrupt`` (probability one byte is flipped), ``late``
(probability it comes ``late_s`` seconds after it should, past the SDKs' ~34 ms timeout by default). Per packet:
``repower`` (probability that one servo it is addressed to loses power for a moment first and comes back torque-off,
RAM at defaults, as a brown-out does; :meth:`~.servo.SimServo.power_cycle`). Per bus: ``sag``
(volts below the nominal supply: servos report it, slow down, and raise their input-voltage alarm below the limit).
Unplugging a servo and duplicate IDs live on :class:`~.bus.SimBus` (``unplug``/``plug``/``add_servo``).
The spec string form is the CLI's: ``"drop=0.01,corrupt=0.005,late=0.01,late_s=0.05,sag=3.0,repower=0.001,seed=7"``.
"""
from __future__ import annotations

import random
from dataclasses import dataclass, field

from ..errors import BusError

KEYS = ("drop", "corrupt", "late", "late_s", "sag", "repower", "seed")


@dataclass
class Faults:
    drop: float = 0.0
    corrupt: float = 0.0
    late: float = 0.0
    late_s: float = 0.05
    sag: float = 0.0
    repower: float = 0.0
    seed: int = 0
    rng: random.Random = field(default=None, repr=False)

    def __post_init__(self):
        for name in ("drop", "corrupt", "late", "repower"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise BusError(f"fault {name}={v} is not a probability between 0 and 1")
        if self.late_s < 0 or self.sag < 0:
            raise BusError("fault late_s and sag must be >= 0")
        if self.rng is None:
            self.rng = random.Random(self.seed)

    @classmethod
    def parse(cls, spec: str, seed: int = 0) -> "Faults":
        """``"drop=0.01,corrupt=0.005"`` -> Faults; a one-line error names the bad item."""
        values: dict = {"seed": seed}
        for item in (spec or "").replace(" ", "").split(","):
            if not item:
                continue
            key, sep, val = item.partition("=")
            if not sep or key not in KEYS:
                raise BusError(f"bad fault {item!r}: use key=value with key one of {', '.join(KEYS)}")
            try:
                values[key] = int(val) if key == "seed" else float(val)
            except ValueError:
                raise BusError(f"bad fault {item!r}: {val!r} is not a number") from None
        return cls(**values)

    def active(self) -> dict:
        return {k: getattr(self, k) for k in ("drop", "corrupt", "late", "sag", "repower") if getattr(self, k)}

    def busy(self) -> bool:
        """Whether any per-reply fault can happen."""
        return bool(self.drop or self.corrupt or self.late)

    def repowers(self) -> bool:
        """Whether a servo loses power as this packet arrives (the ``repower`` fault)."""
        return self.rng.random() < self.repower

    def apply(self, data: bytes) -> tuple[str | None, bytes]:
        """Decide one reply's fate: (None | "drop" | "corrupt" | "late", bytes to send)."""
        if not (self.drop or self.corrupt or self.late):
            return None, data
        r = self.rng.random()
        if r < self.drop:
            return "drop", data
        r -= self.drop
        if r < self.corrupt:
            buf = bytearray(data)
            i = self.rng.randrange(len(buf))
            buf[i] ^= 1 << self.rng.randrange(8)
            return "corrupt", bytes(buf)
        r -= self.corrupt
        if r < self.late:
            return "late", data
        return None, data
