"""The rig's one exception base, and the checks every body-file reader shares.

Errors about a file name the file and, where known, the line. The shared checks are here so that BVH, X3D, seed XML,
glTF and name maps refuse the same things with the same words: text that is not UTF-8, numbers that are not finite
or are too large to mean anything for a body, and hierarchies deeper than any body.
"""
from __future__ import annotations

import os
import re

import numpy as np

#: deepest joint hierarchy a body file may have. Real bodies are under 40 deep (H-Anim LOA 3 included); the bound
#: keeps every walk short and every sum of offsets far from overflow, and readers walk iteratively anyway.
MAX_DEPTH = 512

#: largest magnitude a number in a body file may have. Far above any body in any unit (metres, centimetres,
#: degrees), and far enough below float64's range that FK sums over MAX_DEPTH joints and 4x4 products of glTF
#: transforms stay finite: a reader that accepts a file guarantees finite positions downstream.
MAX_VALUE = 1e9


class RigError(Exception):
    """A problem with a body, a pose or a body file.

    ``str(err)`` reads ``path:line: message`` when a file (and line) is known, so a CLI can print it as is.
    """

    def __init__(self, message: str, file: str | os.PathLike | None = None, line: int | None = None):
        self.message = message
        self.file = os.fspath(file) if file is not None else None
        self.line = line
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = ""
        if self.file is not None:
            where = f"{self.file}:{self.line}: " if self.line is not None else f"{self.file}: "
        return where + self.message


def read_file(path: str | os.PathLike, what: str = "file", binary: bool = False) -> str | bytes:
    """The contents of a file, or a RigError that names it and says why it could not be read.

    Text is strict UTF-8 (a leading BOM is dropped): a stray byte is an error naming its line, never a silent
    U+FFFD that a parser would then misread."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except FileNotFoundError:
        raise RigError(f"no such {what}", path) from None
    except IsADirectoryError:
        raise RigError(f"is a directory, not a {what}", path) from None
    except OSError as e:
        raise RigError(f"cannot read: {e.strerror}", path) from None
    return data if binary else decode_text(data, path)


def decode_text(data: bytes, path: str | os.PathLike | None = None) -> str:
    """``data`` as UTF-8 text (a leading BOM dropped), or a RigError naming the line of the first bad byte."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data[:e.start].count(b"\n") + 1
        col = e.start - (data.rfind(b"\n", 0, e.start) + 1) + 1
        raise RigError(f"not UTF-8 text: byte 0x{data[e.start]:02x} at column {col}", path, line) from None


# numbers as numpy's text reader and the formats' specs write them: ASCII digits, no "1_000", no "\u0661" (Python's
# float() takes both); nan/inf words are read so that the error can say they are not finite
_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|[+-]?(?:nan|inf|infinity)", re.I)
_WHOLE = re.compile(r"[+-]?[0-9]+")


def to_number(token: str) -> float:
    """``token`` as a float, or ValueError when it is not written as a decimal number."""
    if not _NUMBER.fullmatch(token):
        raise ValueError(f"not a number: {token!r}")
    return float(token)


def to_whole(token: str) -> int:
    """``token`` as an int, or ValueError when it is not written as ASCII digits."""
    if not _WHOLE.fullmatch(token):
        raise ValueError(f"not a whole number: {token!r}")
    return int(token)


def bad_number(value: float) -> str | None:
    """Why ``value`` cannot be a number in a body file (not finite, or beyond :data:`MAX_VALUE`), or None."""
    if not np.isfinite(value):
        return f"{value} is not a finite number"
    if abs(value) > MAX_VALUE:
        return f"{value:g} is too large (the limit is {MAX_VALUE:g})"
    return None


def check_numbers(values, what: str, path=None, line: int | None = None, lines=None) -> np.ndarray:
    """``values`` as a float array, or a RigError about the first one :func:`bad_number` refuses.

    ``lines`` (one per row of a 2-D ``values``) names the line of the bad row instead of ``line``."""
    a = np.asarray(values, dtype=np.float64)
    ok = np.isfinite(a) & (np.abs(a) <= MAX_VALUE)
    if ok.all():
        return a
    k = np.unravel_index(int(np.argmin(ok.reshape(-1))), a.shape) if a.ndim else ()
    if lines is not None and a.ndim >= 1:
        line = lines[k[0]]
    raise RigError(f"{what}: {bad_number(float(a[k]))}", path, line)


def check_depth(depth: int, what: str, path=None, line: int | None = None, limit: int = MAX_DEPTH) -> None:
    """A RigError when a hierarchy reaches past ``limit`` (:data:`MAX_DEPTH`) levels."""
    if depth > limit:
        raise RigError(f"{what} is nested more than {limit} levels deep", path, line)
