"""Signals around the motors: SIGTERM read as Ctrl-C while actuators are live, and the exit path sheltered.

A second Ctrl-C (or a SIGTERM after a SIGINT) arriving while the exit path switches torque off must not abort it
half-way: :func:`sheltered` holds such signals back until the safe state is applied, then says once that they came.
Both only act in the main thread (Python delivers signals there); elsewhere they do nothing.
"""
from __future__ import annotations

import signal
import sys
import threading
from contextlib import contextmanager

SHELTERED = (signal.SIGINT, signal.SIGTERM, getattr(signal, "SIGHUP", signal.SIGTERM))


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


#: the signal that last unwound the stack through :func:`terminate_as_interrupt` (for the one line that says so)
last_signal: str | None = None


def _terminate(signum, frame):
    global last_signal
    last_signal = signal.Signals(signum).name
    raise KeyboardInterrupt(f"terminated ({last_signal})")


@contextmanager
def terminate_as_interrupt():
    """While inside, SIGTERM and SIGHUP unwind the stack as Ctrl-C does (so every ``with`` applies its safe state);
    a handler someone else set is kept."""
    old = {}
    if _main_thread():
        for s in set(SHELTERED) - {signal.SIGINT}:
            if signal.getsignal(s) in (signal.SIG_DFL, None):
                old[s] = signal.signal(s, _terminate)
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


@contextmanager
def sheltered(what: str = "the safe state"):
    """Hold SIGINT/SIGTERM/SIGHUP back while inside; afterwards say on stderr that they came (once)."""
    if not _main_thread():
        yield []
        return
    came: list[int] = []
    old = {}
    for s in set(SHELTERED):
        try:
            old[s] = signal.signal(s, lambda signum, frame: came.append(signum))
        except (ValueError, OSError):
            pass
    try:
        yield came
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        if came:
            names = ", ".join(sorted({signal.Signals(c).name for c in came}))
            print(f"marionette: {names} during the exit path: held back until {what} was applied", file=sys.stderr)
