"""Run directories and their manifest ``run.json``: written atomically, never over earlier work."""

from __future__ import annotations

import contextlib
import json
import os
import platform
import tempfile
from datetime import UTC, datetime
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

EXIT_CODES = {"ok": 0, "error": 1, "invalid": 2, "diverged": 3, "interrupted": 130}

_PACKAGES = ("numpy", "scipy", "pydantic", "typer", "rerun-sdk", "mcap", "numba")


class OutputError(OSError):
    """The run directory cannot be used (exists, or cannot be written)."""

    exit_code = 2


def software() -> dict[str, str]:
    """Versions of auvctl, Python and the packages a run depends on."""
    from auvctl import __version__

    out = {"auvctl": __version__, "python": platform.python_version()}
    for name in _PACKAGES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "not installed"
    return out


def utc_stamp(now: datetime | None = None) -> str:
    return (now or datetime.now(UTC)).strftime("%Y%m%dT%H%M%SZ")


def utc_iso(now: datetime | None = None) -> str:
    return (now or datetime.now(UTC)).isoformat(timespec="milliseconds")


def make_run_dir(out: Path | None, default_name: str, force: bool = False, root: Path | None = None) -> Path:
    """Create the run directory.

    ``out`` given: see :func:`prepare_output_dir`. ``out`` not given: ``root/default_name``
    (``root`` defaults to ./logs), with ``-2``, ``-3``... appended if a run of the same second
    exists. Never overwrites a run silently.
    """
    if out is None:
        root = root or Path.cwd() / "logs"
        candidate, i = root / default_name, 1
        while candidate.exists():
            i += 1
            candidate = root / f"{default_name}-{i}"
        out = candidate
    return prepare_output_dir(out, force)


def prepare_output_dir(out: Path, force: bool = False, what: str = "run") -> Path:
    """Create ``out`` for a run (or a report, a comparison...): it must not exist or be empty,
    unless ``force`` (then the files auvctl writes are replaced, nothing else is touched); it must
    be writable. Raises :class:`OutputError` (exit 2) otherwise."""
    out = Path(out)
    if out.exists():
        if not out.is_dir():
            raise OutputError(f"--out {out}: exists and is not a directory; choose another path")
        if any(out.iterdir()) and not force:
            raise OutputError(
                f"--out {out}: the directory exists and is not empty; auvctl never overwrites a {what} "
                "(choose another directory, or pass --force to replace the files auvctl writes there)"
            )
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".auvctl-write-test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise OutputError(f"--out {out}: cannot create or write the {what} directory ({exc.strerror or exc})") from None
    return out


def write_json_atomic(path: Path, data: Any) -> None:
    """Write JSON to a temporary file in the same directory, fsync, then rename over ``path``."""
    text = json.dumps(data, indent=2, sort_keys=False, allow_nan=False, default=_default) + "\n"
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)  # mkstemp makes 0600; a manifest is as readable as any file
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _default(obj: Any):
    import numpy as np

    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON-serialisable: {type(obj).__name__}")


def read_manifest(run_dir: Path) -> dict[str, Any]:
    path = Path(run_dir) / "run.json"
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)
