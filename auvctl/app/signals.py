"""SIGINT and SIGTERM during a command: recorded where they land, acted on at safe points.

The handler only records the signal; :meth:`Signals.check`, called by a command between units
of work (a run's blocks once the sinks have written them, a sweep's chunks, a tuner's batches),
raises :class:`Interrupted`. So no file is cut mid-record, no compiled code is interrupted, and
there is no window in which a signal could escape the command's own handling: the command then
finishes its files and its manifest (status ``interrupted``, exit 130).
"""

from __future__ import annotations

import contextlib
import signal
from types import FrameType
from typing import Any, Literal


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived (``args[0]`` is the signal's name)."""


class Signals:
    """Context manager installing the recording handler for SIGINT and SIGTERM (main thread only)."""

    def __init__(self) -> None:
        self.pending: str | None = None
        self._old: dict[int, Any] = {}

    def _handler(self, signum: int, frame: FrameType | None) -> None:
        self.pending = self.pending or signal.Signals(signum).name

    def __enter__(self) -> Signals:
        for sig in (signal.SIGINT, signal.SIGTERM):
            with contextlib.suppress(ValueError):  # not the main thread: leave the handlers alone
                self._old[sig] = signal.signal(sig, self._handler)
        return self

    def __exit__(self, *exc: object) -> Literal[False]:
        for sig, handler in self._old.items():
            signal.signal(sig, handler)
        return False

    def check(self) -> None:
        """Raise :class:`Interrupted` if a signal came since the command started."""
        if self.pending:
            raise Interrupted(self.pending)


__all__ = ["Interrupted", "Signals"]
