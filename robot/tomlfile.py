"""What every reader of a user's TOML or JSON file needs: UTF-8 text with a named error, and the line of a table
or key (tomlkit keeps no positions), so every error can say ``file:line``."""
from __future__ import annotations

import re
from pathlib import Path

from .errors import RobotError


def line_of(text: str, table: str, key: str | None = None) -> int | None:
    """Line of the header ``[table]`` (dotted names, optionally quoted) in TOML ``text``, or of ``key = `` in it."""
    parts = [r'"?' + re.escape(p) + r'"?' for p in table.split(".")]
    m = re.search(r"^[ \t]*\[\s*" + r"\s*\.\s*".join(parts) + r"\s*\]", text, re.MULTILINE)
    if not m:
        return None
    line = text.count("\n", 0, m.start()) + 1
    if key:
        k = re.compile(r"^[ \t]*" + re.escape(key) + r"\s*=", re.MULTILINE).search(text, m.end())
        nxt = re.compile(r"^[ \t]*\[", re.MULTILINE).search(text, m.end())
        if k and (not nxt or k.start() < nxt.start()):
            line = text.count("\n", 0, k.start()) + 1
    return line


def read_text(path: Path, what: str = "profile file") -> str:
    """A UTF-8 text file, or a RobotError that names it and says why not."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise RobotError(f"no such {what}", path) from None
    except IsADirectoryError:
        raise RobotError(f"is a directory, not a {what}", path) from None
    except OSError as e:
        raise RobotError(f"cannot read: {e.strerror}", path) from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        raise RobotError(f"not UTF-8 text (byte {data[e.start]:#04x}); save the {what} as UTF-8", path, line) \
            from None
