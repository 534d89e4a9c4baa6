"""Opening a file for writing so that nothing already there is replaced and no link is followed.

Every file auvctl writes into a directory it has claimed is created with :func:`create_new`
(``O_CREAT | O_EXCL | O_NOFOLLOW``): if anything is at the path, a regular file or a symbolic
link planted there, the open fails instead of writing through it.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import IO, Any


def umask() -> int:
    """The process's file-creation mask (read without changing it)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def create_new(path: Path | str, mode: str = "wb") -> IO[Any]:
    """Open a new file for writing; fails (``FileExistsError``) if anything, a link included, is at ``path``."""
    fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY | os.O_NOFOLLOW, 0o644 & ~umask())
    return os.fdopen(fd, mode)


__all__ = ["create_new", "umask"]
