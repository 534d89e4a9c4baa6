"""A run's table written to a file (Parquet, CSV), and a run directory read back for it.

The table is :mod:`auvctl.app.table`'s (its names are re-exported here): one row per sample,
``t`` then ``<channel>.<label>`` columns, each column's unit in ``DataFrame.attrs["units"]``.
The files keep the units: in the Parquet file's schema metadata (``units``, a JSON object
column -> unit) and in each Parquet field's metadata (``unit``). A CSV file has two header
lines: the column names, then each column's unit (``""`` for a diagnostic); pandas reads them
with ``header=[0, 1]`` (columns ``(name, unit)``) or skips the units with ``skiprows=[1]``.
Numbers are float64 everywhere; CSV writes each as the shortest text that reads back to the
same float, and NaN as an empty field.

Without ``--out``, ``auvctl export`` writes beside the run: ``<run directory>.<format>`` in the
directory that holds the run directory (:func:`default_path`).

Files are created exclusively (:func:`~auvctl.app.files.create_new`): an existing file is never
overwritten (an :class:`~auvctl.app.files.OutputError`, exit 2).

auvctl is 0.x: a log of an earlier layout is refused (the reader names what it lacks), never
converted.
"""

from __future__ import annotations

import json
from enum import StrEnum
from pathlib import Path
from typing import Any

from auvctl.app.files import OutputError, create_new
from auvctl.app.recorded import RecordedRun, read_run
from auvctl.app.table import NOT_LOGGED, TABLE_CHANNELS, column_name, frame, run_meta, sweep_frame, units


class Format(StrEnum):
    """A file format of ``auvctl export``."""

    PARQUET = "parquet"
    CSV = "csv"


def to_arrow(df: Any) -> Any:
    """The table as a ``pyarrow.Table`` (index dropped): each field's ``unit`` in its metadata; the schema's
    metadata ``units`` (JSON column -> unit), ``auvctl`` (JSON: the run, auvctl's version) and
    pandas' ``PANDAS_ATTRS`` (so ``pandas.read_parquet`` gives back ``attrs``).
    """
    import pyarrow as pa

    from auvctl.app.manifest import software

    table = pa.Table.from_pandas(df, preserve_index=False)
    unit = df.attrs.get("units", {})
    fields = [f.with_metadata({"unit": unit[f.name]}) if f.name in unit else f for f in table.schema]
    meta = dict(table.schema.metadata or {})
    meta[b"units"] = json.dumps(unit).encode()
    meta[b"auvctl"] = json.dumps({"version": software()["auvctl"], "run": df.attrs.get("run")}, default=str).encode()
    meta[b"PANDAS_ATTRS"] = json.dumps(df.attrs, default=str).encode()
    return pa.Table.from_arrays(table.columns, schema=pa.schema(fields, metadata=meta))


def write(df: Any, path: Path, fmt: Format | str) -> Path:
    """Write the table to a new file ``path`` as Parquet or CSV (see the module docstring); returns ``path``.

    A file left half-written by an error is removed. Raises OutputError when ``path`` exists (never
    overwritten) or cannot be created, ValueError when ``fmt`` is not a :class:`Format` (before any
    file is made).
    """
    import pandas as pd

    fmt = Format(fmt)
    path = Path(path)
    try:
        fh = create_new(path, "wb")
    except FileExistsError:
        raise OutputError(
            f"{path}: exists; auvctl never overwrites a file (choose another path with --out, or remove it)"
        ) from None
    except OSError as exc:
        raise OutputError(f"{path}: cannot create the file ({exc.strerror or exc})") from None
    try:
        with fh:
            if fmt is Format.PARQUET:
                import pyarrow.parquet as pq

                pq.write_table(to_arrow(df), fh)
            else:
                unit = df.attrs.get("units", {})
                header = pd.MultiIndex.from_arrays([df.columns, [unit.get(c, "") for c in df.columns]])
                df.set_axis(header, axis=1).to_csv(fh, index=False, mode="wb", encoding="utf-8", lineterminator="\n")
    except BaseException:
        path.unlink(missing_ok=True)  # the file is ours (made just now): leave no half-written table
        raise
    return path


def default_path(run_dir: Path, fmt: Format | str) -> Path:
    """Where ``auvctl export RUN_DIR`` writes without ``--out``: beside the run, as
    ``<run directory's name>.<format>`` in the directory that holds it, absolute (``logs/run1``
    gives ``logs/run1.parquet``; the run directory itself is left as the run wrote it).
    """
    run_dir = Path(run_dir).resolve()
    return run_dir.parent / f"{run_dir.name}.{Format(fmt).value}"


def export_run(run_dir: Path, fmt: Format | str = Format.PARQUET, out: Path | None = None) -> tuple[Path, list[str]]:
    """``auvctl export``: a run directory's samples (from ``run.mcap``) to a new table file.

    Returns the file written and the reading's notices. Raises CompareError or OutputError (exit 2)
    for an unreadable run directory, an existing or uncreatable output file.
    """
    rec = read_run(run_dir)
    df = frame(rec.trajectory, meta=run_meta(rec.manifest, str(Path(run_dir) / "run.mcap")))
    return write(df, out if out is not None else default_path(run_dir, fmt), fmt), rec.notices


__all__ = [
    "NOT_LOGGED",
    "TABLE_CHANNELS",
    "Format",
    "RecordedRun",
    "column_name",
    "default_path",
    "export_run",
    "frame",
    "read_run",
    "run_meta",
    "sweep_frame",
    "to_arrow",
    "units",
    "write",
]
