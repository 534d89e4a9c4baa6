"""A sweep's files: runs.csv and runs.parquet (a row per run), the histograms (hist.png), JSON without NaN."""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from auvctl.app.sweep.specs import GridSpec, VarySpec
from auvctl.app.sweep.stats import ID_COLUMNS, STATE_COLUMNS, metric_columns
from auvctl.dofs import POSITIONS
from auvctl.safeio import create_new, save_figure


def row_columns(rows: Sequence[dict[str, Any]], grid: Sequence[GridSpec], vary: Sequence[VarySpec]) -> list[str]:
    """The columns of runs.csv and runs.parquet, in order: identification, grid, drawn values, state, metrics.

    The metric columns are every other key of the rows, in the order first met.
    """
    gcols, vcols = [g.path for g in grid], [v.path for v in vary]
    return list(ID_COLUMNS) + gcols + vcols + list(STATE_COLUMNS) + metric_columns(rows, gcols + vcols)


def write_csv(path: Path, rows: Sequence[dict[str, Any]], grid: Sequence[GridSpec], vary: Sequence[VarySpec]) -> None:
    """runs.csv (created new, never through a link): a header of :func:`row_columns`, then one line per row.

    Floats are written as ``repr`` (read back exactly, ``nan``/``inf`` as such), a missing value
    (None, or a column the row lacks) as an empty field.
    """
    cols = row_columns(rows, grid, vary)
    with create_new(path, "w") as fh:  # never over a file, never through a link
        w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(
                {k: ("" if r.get(k) is None else (repr(r[k]) if isinstance(r.get(k), float) else r[k])) for k in cols}
            )


def write_parquet(
    path: Path, rows: Sequence[dict[str, Any]], grid: Sequence[GridSpec], vary: Sequence[VarySpec]
) -> None:
    """runs.parquet: the rows of runs.csv with their types (:func:`auvctl.app.export.sweep_frame`).

    A grid column is float64 when every one of its values is a number, else text; the file is
    created new, never through a link.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    from auvctl.app.export import sweep_frame

    df = sweep_frame(rows, row_columns(rows, grid, vary), [g.path for g in grid])
    with create_new(path) as fh:  # never over a file, never through a link
        pq.write_table(pa.Table.from_pandas(df, preserve_index=False), fh)


def plot(path: Path, rows: Sequence[dict[str, Any]], title: str) -> None:
    """Histograms (hist.png) of the final |error| per position DOF, one colour per grid point (ok runs).

    One panel per position (x, y, z [m], psi [rad]), 30 bins; at most the first 8 grid points
    are drawn.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 4, figsize=(14, 3.4))
    groups = sorted({r["grid_point"] for r in rows})
    for ax, p in zip(axes, POSITIONS):
        for g in groups[:8]:
            vals = [
                r[f"{p}_final"]
                for r in rows
                if r["grid_point"] == g and r["status"] == "ok" and r.get(f"{p}_final") is not None
            ]
            if vals:
                ax.hist(vals, bins=30, alpha=0.6, label=f"grid point {g}" if len(groups) > 1 else None)
        ax.set_xlabel(f"final |e_{p}| [{'rad' if p == 'psi' else 'm'}]")
        ax.set_ylabel("runs")
    if len(groups) > 1:
        axes[0].legend(fontsize="small")
    fig.suptitle(title, fontsize="medium")
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def json_safe(obj: Any) -> Any:
    """A copy with NaN and +-inf floats replaced by None, recursively (JSON has no nan/inf; tuples become lists)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    return obj


def dumps(obj: Any) -> str:
    """``obj`` as JSON text indented by 2, non-finite floats written as ``null``, no trailing newline."""
    return json.dumps(json_safe(obj), indent=2)


__all__ = ["dumps", "json_safe", "plot", "row_columns", "write_csv", "write_parquet"]
