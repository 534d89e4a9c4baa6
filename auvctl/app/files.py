"""Output directories and files: created atomically, never shared, never written through a link.

Every command that writes (run, compare, report, sweep, tune) gets its directory from
:func:`output_dir`:

- without ``--out``, a new directory ``<root>/<name>`` (``-2``, ``-3``... appended when it exists),
  made with one ``mkdir`` that fails if the name is taken, so processes started at the same
  second each get their own;
- with ``--out``, that directory: created if absent; refused if it exists and is not empty,
  unless ``force``; refused if it is a symbolic link or not a directory. A directory in use is
  claimed with a lock file made exclusively (``O_EXCL``), so two commands cannot share one.
  ``force`` removes every file name auvctl may write there (not only the ones the new command
  will write: a later command must never mistake an earlier run's file for its own), each
  removed as the link or file it is (a link is unlinked, its target untouched), and nothing else.

Files are made with :func:`create_new` (``O_CREAT | O_EXCL | O_NOFOLLOW``), so a link planted
in the directory is never followed, and JSON with :func:`write_json_atomic` (a temporary file
renamed over the target, which replaces a link instead of writing through it).

The free space and a full disk's errors are :mod:`auvctl.app.disk`'s (its names are re-exported here).
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import tempfile
import unicodedata
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from auvctl.app.disk import NoSpace, disk_full, free_bytes, is_disk_full, no_space
from auvctl.safeio import create_new, umask

LOCK = ".auvctl.lock"


class OutputError(OSError):
    """An output directory or file that cannot be used (exists, in use, a link, unwritable)."""

    exit_code = 2


def path_problem(text: str) -> str | None:
    """What is wrong with a path as typed (one sentence: the fault and what is allowed), or None: a
    control character (a newline would split a printed path over two lines) or a space at either
    end of the path or of one of its components (invisible in every listing); inner spaces are fine.
    """
    bad = sorted({c for c in text if unicodedata.category(c) == "Cc"})
    if bad:
        names = ", ".join(repr(c) for c in bad)
        return f"{text!r}: a path may not hold control characters ({names}); give the path without them"
    if any(part != part.strip() for part in (text, *text.split(os.sep))):
        return f"{text!r}: a path (or a directory in it) may not begin or end with a space; remove those spaces"
    return None


def _mkdir_exclusive(path: Path) -> bool:
    """Make ``path`` (its parents as needed); False if it already exists."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except FileExistsError:  # a parent is a file
        raise NotADirectoryError(errno.ENOTDIR, "Not a directory", str(path.parent)) from None
    try:
        path.mkdir()
    except FileExistsError:
        return False
    return True


def _claim(path: Path) -> None:
    """Take the directory's lock file, or fail: another command is writing there.

    A lock left by a process that no longer exists (killed) is taken over: it is first renamed
    to a name of this process's own, which only one process can do, then made anew."""
    lock = path / LOCK
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY | os.O_NOFOLLOW, 0o644)
        except FileExistsError:
            if not _stale(lock):
                raise OutputError(
                    f"--out {path}: another auvctl command is writing there (it holds {LOCK}); choose another directory"
                ) from None
            try:
                os.rename(lock, path / f"{LOCK}.stale-{os.getpid()}")
                (path / f"{LOCK}.stale-{os.getpid()}").unlink()
            except FileNotFoundError:  # another process took it over first
                pass
            continue
        with os.fdopen(fd, "w") as fh:
            fh.write(f"{os.getpid()}\n")
        return
    raise OutputError(f"--out {path}: another auvctl command is writing there (it holds {LOCK})")


def _stale(lock: Path) -> bool:
    """True if the lock's process is gone (or the lock is unreadable garbage)."""
    try:
        pid = int(lock.read_text().strip() or "0")
    except (OSError, ValueError):
        return True
    if pid <= 0:
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:  # a live process of another user
        return False
    return False


def release(path: Path) -> None:
    """Give the directory's lock back (when the command has written everything); a lock already gone is no error."""
    with contextlib.suppress(FileNotFoundError):
        (path / LOCK).unlink()


def output_dir(
    out: Path | None,
    default_name: str,
    root: Path | None = None,
    force: bool = False,
    what: str = "run",
    owned: Iterable[str] = (),
) -> Path:
    """Create (or, with ``force``, clear) the directory a command writes into, and claim it.

    Without ``out``: a new ``<root>/<default_name>`` (``root`` default ``./logs``). ``force`` clears
    an existing ``out`` of ``owned`` (every name this kind of command may write) instead of refusing
    it; ``what`` is the word for the errors ("run", "report", ...). Call :func:`release` when done.
    Raises OutputError when the directory exists and is not empty (without ``force``), is in use,
    is a link or not a directory, or cannot be created or written.
    """
    problem = path_problem(str(out)) if out is not None else None
    if problem:
        raise OutputError(f"--out {problem}")
    try:
        if out is None:
            root = root or Path.cwd() / "logs"
            i = 1
            while True:
                candidate = root / (default_name if i == 1 else f"{default_name}-{i}")
                if _mkdir_exclusive(candidate):
                    break
                i += 1
            _claim(candidate)
            return candidate
        out = Path(out)
        if out.is_symlink():
            raise OutputError(f"--out {out}: is a symbolic link; auvctl writes only into a real directory")
        if out.exists() and not out.is_dir():
            raise OutputError(f"--out {out}: exists and is not a directory; choose another path")
        created = _mkdir_exclusive(out)
        _claim(out)
        if not created:
            others = [p for p in out.iterdir() if p.name != LOCK]
            if others and not force:
                release(out)
                raise OutputError(
                    f"--out {out}: the directory exists and is not empty; auvctl never overwrites a {what} "
                    "(choose another directory, or pass --force to replace the files auvctl writes there)"
                )
            if force:
                clear(out, owned)
        probe = create_new(out / ".auvctl-write-test")
        probe.close()
        (out / ".auvctl-write-test").unlink()
        return out
    except OutputError:
        raise
    except OSError as exc:
        if disk_full(exc):  # not bad input: exit 1, "no space left on device" (no_space)
            raise
        target = out if out is not None else root
        raise OutputError(
            f"--out {target}: cannot create or write the {what} directory ({exc.strerror or exc})"
        ) from None


def clear(directory: Path, owned: Iterable[str]) -> list[str]:
    """Remove the entries named ``owned`` from ``directory`` (``--force``); return the names removed, in order.

    A name not present is skipped; a symbolic link is unlinked (its target untouched), a directory
    removed with its contents.
    """
    import shutil

    removed = []
    for name in owned:
        p = directory / name
        if p.is_symlink() or p.is_file():
            p.unlink()
        elif p.is_dir():
            shutil.rmtree(p)
        else:
            continue
        removed.append(name)
    return removed


def write_json_atomic(path: Path, data: Any) -> None:
    """Write JSON to a temporary file in the same directory, fsync, then rename it over ``path``.

    A link at ``path`` is replaced, never written through. Indented by 2; numpy scalars and arrays
    and :class:`~pathlib.Path` are converted; NaN and infinity raise ValueError, anything else not
    serialisable TypeError. On an OSError the temporary file is removed and ``path`` left as it was.
    """
    text = json.dumps(data, indent=2, sort_keys=False, allow_nan=False, default=_default) + "\n"
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~umask())  # mkstemp makes 0600; a manifest is as readable as any file
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _default(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON-serialisable: {type(obj).__name__}")


__all__ = [
    "LOCK",
    "NoSpace",
    "OutputError",
    "clear",
    "create_new",
    "disk_full",
    "free_bytes",
    "is_disk_full",
    "no_space",
    "output_dir",
    "path_problem",
    "release",
    "write_json_atomic",
]
