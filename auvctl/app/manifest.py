"""The manifests commands leave (``run.json``, ``compare.json``, ``sweep.json``, ``tune.json``).

A manifest is written atomically (:func:`~auvctl.app.files.write_json_atomic`) when a command
starts, with status ``running``, and again when it ends, however it ends: :class:`Manifest`
makes the last write from a ``finally`` block, so no path out of a command leaves ``running``.
"""

from __future__ import annotations

import json
import platform
from datetime import UTC, datetime
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

from auvctl.app.files import write_json_atomic

_PACKAGES = ("numpy", "scipy", "pydantic", "typer", "rerun-sdk", "mcap", "numba", "pandas", "pyarrow", "optuna")


class ManifestError(ValueError):
    """A manifest that is not one of ours (unreadable, not JSON, not a table)."""

    exit_code = 2


def software(*more: str) -> dict[str, str]:
    """Versions of auvctl, Python and the packages a run depends on, then of the packages ``more``."""
    out = {"python": platform.python_version()}
    for name in ("auvctl", *_PACKAGES, *more):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "not installed"
    return out


def utc_stamp(now: datetime | None = None) -> str:
    """The time (expected in UTC, not converted; default now) as in directory names: ``20261214T010203Z``."""
    return (now or datetime.now(UTC)).strftime("%Y%m%dT%H%M%SZ")


def utc_iso(now: datetime | None = None) -> str:
    """The time (default now, UTC) in ISO 8601 with milliseconds, its own offset kept, e.g.
    ``2026-12-14T01:02:03.456+00:00``.
    """
    return (now or datetime.now(UTC)).isoformat(timespec="milliseconds")


def read_manifest(directory: Path, name: str = "run.json") -> dict[str, Any]:
    """The manifest ``name`` (``run.json``, ``compare.json``, ``sweep.json``, ``tune.json``) of a
    directory; ManifestError, naming the file, when it is missing, unreadable or not a JSON object.
    """
    path = Path(directory) / name
    try:
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
    except FileNotFoundError:
        raise ManifestError(f"{path}: no such file (not a directory auvctl wrote)") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ManifestError(f"{path}: not a manifest auvctl can read ({exc})") from None
    if not isinstance(data, dict):
        raise ManifestError(f"{path}: not a manifest auvctl wrote (a JSON {type(data).__name__}, not an object)")
    return data


RESERVE = 64 * 1024  # bytes the first write reserves for the last one (a full disk)


class Manifest:
    """A manifest file kept current: :meth:`write` at the start, :meth:`update` as the command goes,
    :meth:`finish` at the end, which succeeds on a full disk in the room :meth:`reserve` kept.

    ``data`` is held (not copied); nothing is written until :meth:`write`.
    """

    def __init__(self, path: Path, data: dict[str, Any]):
        self.path = Path(path)
        self.data = data

    def write(self) -> None:
        """Write the manifest as it is now (atomically)."""
        write_json_atomic(self.path, self.data)

    def update(self, **fields: Any) -> None:
        """Set top-level fields (e.g. ``status="ok"``) and write."""
        self.data.update(fields)
        self.write()

    def reserve(self, nbytes: int = RESERVE) -> None:
        """Pad the file with ``nbytes`` of JSON whitespace so that :meth:`finish` can write in place on a full disk."""
        with open(self.path, "a", encoding="utf-8") as fh:
            fh.write(" " * nbytes)

    def finish(self, **fields: Any) -> None:
        """The last write: atomic; on a full disk, in place, in the room :meth:`reserve` kept.

        Raises OSError when the disk is full and the manifest does not fit in the file as it is (or
        for another error than a full disk).
        """
        from auvctl.app.files import disk_full

        self.data.update(fields)
        try:
            self.write()
        except OSError as exc:
            if not disk_full(exc) or not self.path.is_file():
                raise
            text = json.dumps(self.data, indent=1, allow_nan=False, default=str).encode()
            size = self.path.stat().st_size
            if len(text) > size:
                raise
            with open(self.path, "r+b") as fh:
                fh.write(text + b" " * (size - len(text)))


__all__ = ["RESERVE", "Manifest", "ManifestError", "read_manifest", "software", "utc_iso", "utc_stamp"]
