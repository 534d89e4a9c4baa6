"""Disk space: how much is free, a full disk's errors told apart, a command refused before it
writes for want of room (:class:`NoSpace`), and the one paragraph a full disk gets (:func:`no_space`).

A full disk is not bad input: it is exit 1, never a traceback, and the message names the file
that could not be written and the space free there.
"""

from __future__ import annotations

import errno
from pathlib import Path


def free_bytes(path: Path) -> int | None:
    """Free space [B] for this process on the file system that holds ``path`` (or would: its nearest
    existing parent); None when it cannot be told.
    """
    import shutil

    p = Path(path).absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    try:
        return shutil.disk_usage(p).free
    except OSError:
        return None


def is_disk_full(exc: BaseException | None) -> bool:
    """True for the error of a full disk or quota, also wrapped by another (a log writer's worker)."""
    seen = 0
    while exc is not None and seen < 10:
        if disk_full(exc) or "No space left on device" in str(exc) or "Disk quota exceeded" in str(exc):
            return True
        exc = exc.__cause__ or exc.__context__
        seen += 1
    return False


def disk_full(exc: BaseException) -> bool:
    """True for an :class:`OSError` of a full disk or quota (``ENOSPC``, ``EDQUOT``)."""
    return isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EDQUOT)


def _size(n: int) -> str:
    """A byte count as the messages print it (MB, or kB below one MB)."""
    return f"{n / 2**20:,.1f} MB" if n >= 2**20 else f"{n / 2**10:,.0f} kB"


class NoSpace(OSError):
    """Less free space than a command's files need: refused before anything is written (exit 1).

    ``message`` is the paragraph, ``no space left on device: ...`` with the numbers.
    """

    def __init__(self, message: str):
        super().__init__(errno.ENOSPC, message)

    def __str__(self) -> str:
        return str(self.strerror)

    @staticmethod
    def check(where: Path, needed: int, what: str, fewer: str = "--log-every N, --no-rerun, --no-mcap") -> None:
        """Raise :class:`NoSpace` when the file system of ``where`` has less than ``needed`` bytes free.

        ``needed`` is an upper-bound estimate for ``what`` (``the run's files``); ``fewer`` says how to
        write less. Nothing is refused when the free space cannot be told.
        """
        free = free_bytes(where)
        if free is not None and free < needed:
            raise NoSpace(
                f"no space left on device: {what} need about {_size(needed)} and {where} has {_size(free)} free; "
                f"free some space, write elsewhere (--out), or write less ({fewer})"
            )


def no_space(exc: OSError, where: Path | None = None) -> str:
    """The one paragraph a full disk gets: ``no space left on device: <file> ...``, with the space
    free there and what to do; the file is ``exc.filename``, else ``where``.
    """
    if isinstance(exc, NoSpace):
        return str(exc)
    target = exc.filename or where
    free = free_bytes(Path(target)) if target else None
    what = f"{target} could not be written" if target else "a file could not be written"
    room = f" ({_size(free)} free there)" if free is not None else ""
    quota = " (disk quota exceeded)" if exc.errno == errno.EDQUOT else ""
    return f"no space left on device{quota}: {what}{room}; free some space, or write elsewhere (--out)"


__all__ = ["NoSpace", "disk_full", "free_bytes", "is_disk_full", "no_space"]
