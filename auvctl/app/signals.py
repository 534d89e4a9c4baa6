"""SIGINT and SIGTERM during a command: recorded where they land, acted on at safe points.

The handler only records the signal; :meth:`Signals.check`, called by a command between units
of work (a run's blocks once the sinks have written them, a sweep's chunks, a tuner's batches),
raises :class:`Interrupted`. So no file is cut mid-record, no compiled code is interrupted, and
there is no window in which a signal could escape the command's own handling: the command then
finishes its files and its manifest (status ``interrupted``, exit 130).

A law on the Python path is the exception to "between units of work", since one of its samples
can take any time: :mod:`auvctl.sim.interrupts` calls :meth:`Signals.check` before each of its
samples, and a signal that lands while the main thread is inside such a law raises
:class:`Interrupted` there and then (the sample in progress is dropped, the ones before it are
written). A second signal is recorded, never raised outside a law, so it cannot cut the final
writing short.
"""

from __future__ import annotations

import contextlib
import signal
from types import FrameType
from typing import Any, Literal

from auvctl.sim import interrupts

_HOLD = False  # set by the command line: a stopped command's handlers stay until the process ends


def hold_after_stop() -> None:
    """For a process that ends with its command (the CLI): once a signal has stopped a command, later
    ones stay recorded, never acted on, until the process exits. Restoring the interpreter's handler
    would let a second Ctrl-C, landing while the exit status unwinds, turn exit 130 into a death by
    SIGINT. Library callers (the API, a notebook) get their handlers back as before."""
    global _HOLD
    _HOLD = True


def ignore_from_now() -> None:
    """For a process exiting 130 (a signal stopped its command): ignore SIGINT and SIGTERM from now
    on. The interpreter's finalization resets every Python-level handler to the default action
    (CPython's ``_PySignal_Fini``) and leaves ignored signals alone, so a second Ctrl-C landing
    while the modules are torn down would otherwise kill the exiting process by SIGINT."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        with contextlib.suppress(ValueError):  # not the main thread
            signal.signal(sig, signal.SIG_IGN)


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived (``args[0]`` is the signal's name)."""


class Signals:
    """Context manager installing the recording handler for SIGINT and SIGTERM (main thread only)."""

    def __init__(self) -> None:
        self.pending: str | None = None
        self._old: dict[int, Any] = {}
        self._watch: contextlib.ExitStack | None = None

    def _handler(self, signum: int, frame: FrameType | None) -> None:
        first = self.pending is None
        self.pending = self.pending or signal.Signals(signum).name
        if first and interrupts.in_law():  # inside a Python-path law: abandon its sample now
            raise Interrupted(self.pending)

    def __enter__(self) -> Signals:
        for sig in (signal.SIGINT, signal.SIGTERM):
            with contextlib.suppress(ValueError):  # not the main thread: leave the handlers alone
                self._old[sig] = signal.signal(sig, self._handler)
        if self._old:
            self._watch = contextlib.ExitStack()
            self._watch.enter_context(interrupts.watch(self.check))
        return self

    def __exit__(self, *exc: object) -> Literal[False]:
        if self._watch is not None:
            self._watch.close()
            self._watch = None
        held = _HOLD and self.pending is not None  # stopped, in the CLI: the handler only records from now on
        for sig, handler in () if held else self._old.items():
            signal.signal(sig, handler)
        return False

    def check(self) -> None:
        """Raise :class:`Interrupted` if a signal came since the command started."""
        if self.pending:
            raise Interrupted(self.pending)


__all__ = ["Interrupted", "Signals", "hold_after_stop", "ignore_from_now"]
