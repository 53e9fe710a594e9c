"""Register values <-> register bytes, in batches: decoding (two's complement or sign-magnitude, either byte
order), refusing values that do not fit, packing, and the struct/numpy formats that do it in one step."""
from __future__ import annotations

import numpy as np

from .errors import BusError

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
    lo, hi = value_range(size, signed)
    if min(out) < lo or max(out) > hi:
        bad = next(x for x in out if not lo <= x <= hi)
        raise BusError(f"{what}: value {bad} is outside {lo}..{hi}")
    return out


def value_range(size: int, signed: tuple[str, int] | None) -> tuple[int, int]:
    """The lowest and highest value a register of ``size`` bytes and encoding ``signed`` holds."""
    if signed is None:
        return 0, (1 << (8 * size)) - 1
    kind, bits = signed
    if kind == "twos":
        return -(1 << (8 * size - 1)), (1 << (8 * size - 1)) - 1
    return -(1 << bits) + 1, (1 << bits) - 1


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


# ---- one value (the simulator's servos work a register at a time) ----
def encode_signed(value: int, encoding: tuple[str, int], size: int) -> int:
    """A signed integer -> the unsigned register value (two's complement or sign-magnitude)."""
    kind, bits = encoding
    if kind == "twos":
        return value & ((1 << (8 * size)) - 1)
    magnitude = min(abs(int(value)), (1 << bits) - 1)
    return magnitude | (1 << bits) if value < 0 else magnitude


def decode_signed(raw: int, encoding: tuple[str, int], size: int) -> int:
    """The unsigned register value -> a signed integer."""
    kind, bits = encoding
    if kind == "twos":
        width = 8 * size
        raw &= (1 << width) - 1
        return raw - (1 << width) if raw >> (width - 1) else raw
    return -(raw & ((1 << bits) - 1)) if raw & (1 << bits) else raw & ((1 << bits) - 1)
