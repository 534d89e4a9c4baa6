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
    """Open a new file for writing; fails (``FileExistsError``) if anything, a link included, is at ``path``.

    The file is created with permissions ``0o644`` less the process's :func:`umask`.

    Parameters
    ----------
    path : Path or str
        Where to create the file; nothing may exist there yet.
    mode : str
        The :func:`os.fdopen` mode of the returned object: ``"wb"`` (bytes) or ``"w"`` (text: UTF-8,
        line endings written as given).

    Returns
    -------
    IO
        The open file, positioned at its start; close it (a ``with`` block) when done.

    Raises
    ------
    FileExistsError
        Anything, a dangling symbolic link included, is already at ``path``.
    OSError
        Any other failure to create it (a missing directory, no permission).
    """
    fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY | os.O_NOFOLLOW, 0o644 & ~umask())
    return os.fdopen(fd, mode, encoding=None if "b" in mode else "utf-8", newline=None if "b" in mode else "")


def write_new(path: Path | str, data: str | bytes) -> None:
    """Write ``data`` to a new file at ``path`` (:func:`create_new`: nothing replaced, no link followed).

    Parameters
    ----------
    path : Path or str
        Where to create the file; nothing may exist there yet.
    data : str or bytes
        The whole content; text is written as UTF-8, its line endings as given.

    Raises
    ------
    FileExistsError
        Anything, a dangling symbolic link included, is already at ``path``.
    """
    if isinstance(data, str):
        with create_new(path, "w") as fh:
            fh.write(data)
    else:
        with create_new(path) as fh:
            fh.write(data)


def save_figure(fig: Any, path: Path | str, **savefig: Any) -> None:
    """Save a matplotlib figure as a new PNG at ``path`` (:func:`create_new`: nothing replaced, no link followed).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure to save.
    path : Path or str
        Where to create the PNG file; nothing may exist there yet.
    **savefig
        Passed to :meth:`matplotlib.figure.Figure.savefig` (``dpi``, ...); the format is PNG.

    Raises
    ------
    FileExistsError
        Anything, a dangling symbolic link included, is already at ``path``.
    """
    with create_new(path) as fh:
        fig.savefig(fh, format="png", **savefig)


__all__ = ["create_new", "save_figure", "umask", "write_new"]
