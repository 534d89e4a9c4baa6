"""Reading scenario and vehicle files safely: regular files only, bounded in size and nesting.

A path given as a scenario or a vehicle may be anything: a directory, a device (``/dev/zero``
never ends), a named pipe (a read waits for a writer), a kernel pseudo-file (``/proc/kmsg``
waits for the next kernel message), a symlink to any of these. So the file is checked before
it is read, and read without ever blocking:

- only regular files are read; anything else is named for what it is;
- the size is capped (:data:`MAX_BYTES`), and a file that reports 0 bytes is not read (it is
  empty, or a pseudo-file under ``/proc`` or ``/sys``, whose size is always reported as 0);
- the file is opened with ``O_NONBLOCK`` and checked again on the open descriptor, so a file
  swapped for a pipe between the check and the open still cannot block;
- the text is UTF-8; a byte-order mark at its start (written by some Windows editors) is dropped;
- TOML tables and arrays may nest at most :data:`MAX_DEPTH` deep (deeper documents made the
  parser, the copy and the validation recurse until Python's stack ran out).
"""

from __future__ import annotations

import errno
import os
import stat
import tomllib
from pathlib import Path
from typing import Any

from auvctl.scenario.errors import ScenarioError

MAX_BYTES = 1 << 20
"""Largest scenario or vehicle file read [bytes]. Not in the paper: chosen because the shipped
files are under 4 kB; 1 MiB leaves room for generated ones while a path to a log or a binary
by mistake is refused at once instead of being parsed."""

MAX_DEPTH = 32
"""Deepest nesting of tables and arrays in a scenario document. Not in the paper: chosen because
the deepest the schema needs is 5 (``controllers.openloop.force.surge.terms``) plus 2 per level
of a sum of sums, so 32 allows a dozen nested sums, far below where Python's recursion fails
(about 190 levels)."""


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISFIFO(mode):
        return "a named pipe (FIFO)"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def _refuse(path: Path, what: str, message: str, owner: Path | str | None, field: str | None) -> ScenarioError:
    """The error for a file that cannot be read: named by the file that refers to it, if any."""
    if owner is not None:
        return ScenarioError(f"the {what} {path} {message}", file=owner, field=field)
    return ScenarioError(f"the {what} {message}", file=path, field=field)


def check_regular(
    path: Path, what: str = "scenario file", owner: Path | str | None = None, field: str | None = None
) -> os.stat_result:
    """The ``stat`` of ``path`` if it is a regular file that may be read, else a ScenarioError.

    Parameters
    ----------
    path : Path
        The file (a symlink is followed, and named as one in the error).
    what : str
        What the file is meant to be ("scenario file", "vehicle file"), for the message.
    owner : Path or str, optional
        The file that names ``path`` (the scenario, for its vehicle file): the error names it.
    field : str, optional
        The field that names ``path`` (``vehicle``), for the message.

    Raises
    ------
    ScenarioError
        The path does not exist, cannot be reached, is not a regular file, is larger than
        :data:`MAX_BYTES` or reports 0 bytes.
    """
    is_ = "is "
    try:
        if path.is_symlink():
            is_ = f"is a symlink to {os.readlink(path)}, which is "
    except (OSError, ValueError):
        pass
    try:
        st = os.stat(path)
    except ValueError:  # an embedded NUL byte
        raise _refuse(path, what, "has a NUL byte in its path", owner, field) from None
    except FileNotFoundError:
        message = "does not exist" if is_ == "is " else is_.removesuffix("is ") + "does not exist"
        raise _refuse(path, what, message, owner, field) from None
    except NotADirectoryError:
        message = "does not exist (a part of its path is a file, not a directory)"
        raise _refuse(path, what, message, owner, field) from None
    except PermissionError:
        raise _refuse(path, what, "cannot be reached (permission denied)", owner, field) from None
    except OSError as exc:
        reason = "a loop of symlinks" if exc.errno == errno.ELOOP else (exc.strerror or str(exc))
        raise _refuse(path, what, f"cannot be reached ({reason})", owner, field) from None
    if not stat.S_ISREG(st.st_mode):
        raise _refuse(path, what, f"{is_}{_kind(st.st_mode)}: only regular files are read", owner, field)
    if st.st_size > MAX_BYTES:
        message = f"{is_}{st.st_size} bytes long, more than the {MAX_BYTES} allowed"
        raise _refuse(path, what, message, owner, field)
    if st.st_size == 0:
        message = f"{is_}empty (0 bytes; pseudo-files under /proc and /sys report 0 bytes and are not read)"
        raise _refuse(path, what, message, owner, field)
    return st


def read_text(
    path: Path, what: str = "scenario file", owner: Path | str | None = None, field: str | None = None
) -> str:
    """The UTF-8 text of a regular file (a leading byte-order mark dropped); never blocks.

    Parameters
    ----------
    path : Path
        The file (a symlink is followed, and named as one in an error).
    what : str
        What the file is meant to be ("scenario file", "vehicle file"), for the message.
    owner : Path or str, optional
        The file that names ``path`` (the scenario, for its vehicle file): the error names it.
    field : str, optional
        The field that names ``path`` (``vehicle``), for the message.

    Returns
    -------
    str
        The decoded text, at most :data:`MAX_BYTES` bytes of UTF-8.

    Raises
    ------
    ScenarioError
        See :func:`check_regular`; also a file that cannot be read or is not UTF-8.
    """
    before = check_regular(path, what, owner, field)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY | os.O_CLOEXEC)
    except OSError as exc:
        raise _refuse(path, what, f"cannot be opened ({exc.strerror or exc})", owner, field) from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or (st.st_dev, st.st_ino) != (before.st_dev, before.st_ino):
            raise _refuse(path, what, "changed while it was opened: only regular files are read", owner, field)
        chunks, total = [], 0
        while total <= MAX_BYTES:
            chunk = os.read(fd, 1 << 16)
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
    except BlockingIOError:
        raise _refuse(path, what, "has nothing to read now (a read would block)", owner, field) from None
    except OSError as exc:
        raise _refuse(path, what, f"cannot be read ({exc.strerror or exc})", owner, field) from None
    finally:
        os.close(fd)
    if total > MAX_BYTES:
        raise _refuse(path, what, f"grew past the {MAX_BYTES} bytes allowed while it was read", owner, field)
    data = b"".join(chunks)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        message = f"is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})"
        raise _refuse(path, what, message, owner, field) from None


def too_deep(value: Any, limit: int = MAX_DEPTH) -> bool:
    """Whether tables (dicts) and arrays (lists) nest more than ``limit`` deep in ``value``.

    Recursive, but never deeper than ``limit`` + 1 calls whatever the input.

    Parameters
    ----------
    value : Any
        A parsed document or a part of one (dicts, lists and scalars).
    limit : int
        The most levels of dicts and lists allowed, ``value`` itself being the first.

    Returns
    -------
    bool
        True when some chain of nested dicts and lists, from ``value`` down, has more than
        ``limit`` levels (so ``too_deep({}, 0)`` is True); False for a scalar.
    """
    if isinstance(value, dict):
        children: Any = value.values()
    elif isinstance(value, list):
        children = value
    else:
        return False
    if limit <= 0:
        return True
    return any(isinstance(child, (dict, list)) and too_deep(child, limit - 1) for child in children)


class _TooDeep(Exception):
    pass


def _copy(value: Any, limit: int) -> Any:
    if isinstance(value, dict):
        if limit <= 0:
            raise _TooDeep
        return {k: _copy(v, limit - 1) if isinstance(v, (dict, list)) else v for k, v in value.items()}
    if isinstance(value, list):
        if limit <= 0:
            raise _TooDeep
        return [_copy(v, limit - 1) if isinstance(v, (dict, list)) else v for v in value]
    return value


def copy_document(doc: Any, file: Path | str | None, where: str = "the document") -> Any:
    """A copy of a parsed document's tables and arrays, refused if it nests deeper than :data:`MAX_DEPTH`.

    One pass does what ``copy.deepcopy`` and :func:`check_depth` did in two (a sweep builds a
    scenario per run from one document: this is most of what building a run cost). The scalars
    (str, int, float, bool, TOML dates) are immutable and shared.

    Parameters
    ----------
    doc : Any
        The parsed document (dicts, lists and scalars, as read from TOML or JSON).
    file : Path or str or None
        The file it came from, named in the error.
    where : str
        What the document is, for the message.

    Returns
    -------
    Any
        The copy: new dicts and lists all the way down, the same scalars.

    Raises
    ------
    ScenarioError
        ``doc`` nests too deep (the same refusal as :func:`check_depth`).
    """
    try:
        return _copy(doc, MAX_DEPTH)
    except _TooDeep:
        raise _too_deep(file, where) from None


def check_depth(doc: Any, file: Path | str | None, where: str = "the document") -> None:
    """Refuse a document nested deeper than :data:`MAX_DEPTH`.

    Parameters
    ----------
    doc : Any
        The parsed document (a dict as read from TOML, perhaps overridden).
    file : Path or str or None
        The file it came from, named in the error.
    where : str
        What the document is, for the message (``the scenario after the overrides``).

    Raises
    ------
    ScenarioError
        ``doc`` nests too deep (:func:`too_deep`).
    """
    if too_deep(doc):
        raise _too_deep(file, where)


def _too_deep(file: Path | str | None, where: str) -> ScenarioError:
    return ScenarioError(
        f"{where} nests tables and arrays more than {MAX_DEPTH} levels deep (the limit; a scenario needs "
        "at most a dozen even with sums of sums)",
        file=file,
    )


def parse_toml(text: str, path: Path | str | None, what: str = "scenario file") -> dict[str, Any]:
    """Parse TOML text (safe: ``tomllib``, data only), checking its nesting depth.

    Parameters
    ----------
    text : str
        The TOML source.
    path : Path or str or None
        The file it came from, named in the error.
    what : str
        What the file is ("scenario file", "vehicle file"), for the message.

    Returns
    -------
    dict of str to Any
        The document.

    Raises
    ------
    ScenarioError
        A syntax error (with its line), or nesting deeper than :data:`MAX_DEPTH`.
    """
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        # tomllib's message ends with "(at line L, column C)".
        raise ScenarioError(f"TOML syntax error: {exc}", file=path, line=getattr(exc, "lineno", None)) from None
    except RecursionError:
        raise ScenarioError(
            f"the {what} nests arrays or inline tables more than {MAX_DEPTH} levels deep (the limit)", file=path
        ) from None
    check_depth(doc, path, f"the {what}")
    return doc


def read_toml(
    path: Path, what: str = "scenario file", owner: Path | str | None = None, field: str | None = None
) -> tuple[dict[str, Any], str]:
    """The parsed document and the text of a TOML file (see :func:`read_text`, :func:`parse_toml`).

    Parameters
    ----------
    path : Path
        The file (a symlink is followed, and named as one in an error).
    what : str
        What the file is meant to be ("scenario file", "vehicle file"), for the message.
    owner : Path or str, optional
        The file that names ``path`` (the scenario, for its vehicle file): the error names it.
    field : str, optional
        The field that names ``path`` (``vehicle``), for the message.

    Returns
    -------
    doc : dict of str to Any
        The parsed document.
    text : str
        Its source, for line numbers in later errors.

    Raises
    ------
    ScenarioError
        The file cannot be read (:func:`read_text`), is not TOML, or nests too deep.
    """
    text = read_text(path, what, owner, field)
    return parse_toml(text, path, what), text


__all__ = [
    "MAX_BYTES",
    "MAX_DEPTH",
    "check_depth",
    "check_regular",
    "copy_document",
    "parse_toml",
    "read_text",
    "read_toml",
    "too_deep",
]
