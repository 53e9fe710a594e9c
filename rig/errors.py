"""The rig's one exception base. Errors about a file name the file and, where known, the line."""
from __future__ import annotations

import os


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
    """The contents of a file, or a RigError that names it and says why it could not be read."""
    try:
        with open(path, "rb" if binary else "r", **({} if binary else {"encoding": "utf-8", "errors": "replace"})) as f:
            return f.read()
    except FileNotFoundError:
        raise RigError(f"no such {what}", path) from None
    except IsADirectoryError:
        raise RigError(f"is a directory, not a {what}", path) from None
    except OSError as e:
        raise RigError(f"cannot read: {e.strerror}", path) from None
