"""What every reader of a user's TOML or JSON file needs: UTF-8 text with a named error, and the line of a table
or key (tomlkit keeps no positions), so every error can say ``file:line``."""
from __future__ import annotations

import re
from pathlib import Path

from rig.errors import RigError, read_file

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
    """A UTF-8 text file, or a RobotError that names it (and the line of a stray byte) and says why not: rig's
    reader, whose errors become this room's."""
    try:
        return read_file(path, what)
    except RigError as e:
        raise RobotError(e.message, e.file, e.line) from None
