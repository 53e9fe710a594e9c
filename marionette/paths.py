"""Paths checked before anything is opened or any motor touched: the right extension, a folder that exists and can
be written, a file that can be read. Each problem is one usage line (exit status 2)."""
from __future__ import annotations

import os
from pathlib import Path

import typer


def output(path: Path, suffixes: tuple[str, ...], option: str) -> Path:
    """``path`` to be written: one of ``suffixes`` (".mcap"), in a writable folder, not a folder itself."""
    def bad(why: str):
        return typer.BadParameter(why, param_hint=option)
    if path.suffix.lower() not in suffixes:
        raise bad(f"must be a {' or '.join(suffixes)} file, got {str(path)!r}")
    if path.is_dir():
        raise bad(f"{str(path)!r} is a directory")
    folder = path.parent
    if not folder.is_dir():
        raise bad(f"no such directory {str(folder)!r}")
    if not os.access(folder, os.W_OK | os.X_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise bad(f"cannot write {str(path)!r}")
    return path


def readable(path: Path, option: str) -> Path:
    """``path`` to be read: an existing, readable file."""
    if not path.is_file():
        raise typer.BadParameter(f"no such file {str(path)!r}", param_hint=option)
    if not os.access(path, os.R_OK):
        raise typer.BadParameter(f"cannot read {str(path)!r}", param_hint=option)
    return path
