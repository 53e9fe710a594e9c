"""`marionette`: one typer sub-app or command per verb group, every error one line on stderr with exit status 2.

Each module in :mod:`marionette.commands` exposes ``register(app)``; the list below is the whole CLI.
"""
from __future__ import annotations

import importlib
import os
import sys

import typer

from drivers import BusError
from retarget import RetargetError
from robot import RobotError
from rig import RigError
from viewer import ViewerError

USER_ERRORS = (RigError, BusError, RobotError, RetargetError, ViewerError)
COMMAND_MODULES = ("rig", "sim", "serial", "calibrate", "ik", "walk", "view", "puppet", "demo", "retarget")

app = typer.Typer(name="marionette", no_args_is_help=True, add_completion=False, pretty_exceptions_enable=False,
                  help="Hardware puppeteering and robot retargeting on simulated or real servo buses.")

for _name in COMMAND_MODULES:
    try:
        _mod = importlib.import_module(f"marionette.commands.{_name}")
    except ModuleNotFoundError as _e:  # a command group still being built must not take the others down
        if _e.name != f"marionette.commands.{_name}":
            raise
        continue
    _mod.register(app)


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit status (0 ok, 2 for any error, 130 interrupted)."""
    try:
        # with standalone_mode off, a command's `raise typer.Exit(n)` comes back as the return value
        rc = app(args=argv, standalone_mode=False)
    except typer.Exit as e:
        return e.exit_code
    except (typer.Abort, KeyboardInterrupt):
        print("marionette: interrupted", file=sys.stderr)
        return 130
    except typer.TyperException as e:  # usage errors: bad option, missing argument, bad value
        msg = e.format_message() if hasattr(e, "format_message") else str(e)
        if msg:  # a bare `marionette` has already printed its help
            print(f"marionette: {msg}", file=sys.stderr)
        return getattr(e, "exit_code", 2) or 2
    except USER_ERRORS as e:
        print(f"marionette: {e}", file=sys.stderr)
        return 2
    except Exception as e:  # a traceback is a bug; show it on request, never by default
        if os.environ.get("MARIONETTE_DEBUG"):
            raise
        kind = "" if isinstance(e, OSError) else f"internal error: {type(e).__name__}: "
        print(f"marionette: {kind}{e} (MARIONETTE_DEBUG=1 shows the traceback)", file=sys.stderr)
        return 2
    return rc if isinstance(rc, int) else 0


def run() -> None:
    """Console-script entry point."""
    sys.exit(main())
