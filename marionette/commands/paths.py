"""Output paths checked before anything runs: a run must not drive motors for minutes and then fail to save."""
from __future__ import annotations

import os
from pathlib import Path

import typer


def check_output(path: Path, suffixes: tuple[str, ...], option: str) -> Path:
    """``path`` has one of ``suffixes`` and its folder exists and is writable; else a usage error naming ``option``."""
    if path.suffix.lower() not in suffixes:
        raise typer.BadParameter(f"{path} must end in {' or '.join(suffixes)} (that is the format written)",
                                 param_hint=option)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise typer.BadParameter(f"folder {folder} does not exist", param_hint=option)
    if path.is_dir():
        raise typer.BadParameter(f"{path} is a folder", param_hint=option)
    if not os.access(folder, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise typer.BadParameter(f"cannot write {path}: permission denied", param_hint=option)
    return path
