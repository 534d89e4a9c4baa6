"""A sweep's files: runs.csv and runs.parquet (a row per run), the histograms (hist.png), JSON without NaN."""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from auvctl.app.sweep.plan import GridSpec, VarySpec
from auvctl.app.sweep.stats import ID_COLUMNS, STATE_COLUMNS, metric_columns
from auvctl.dofs import POSITIONS


def row_columns(rows: Sequence[dict[str, Any]], grid: Sequence[GridSpec], vary: Sequence[VarySpec]) -> list[str]:
    """The columns of runs.csv and runs.parquet, in order: identification, grid, drawn values, state, metrics."""
    gcols, vcols = [g.path for g in grid], [v.path for v in vary]
    return list(ID_COLUMNS) + gcols + vcols + list(STATE_COLUMNS) + metric_columns(rows, gcols + vcols)


def write_csv(path: Path, rows: Sequence[dict[str, Any]], grid: Sequence[GridSpec], vary: Sequence[VarySpec]) -> None:
    cols = row_columns(rows, grid, vary)
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(
                {k: ("" if r.get(k) is None else (repr(r[k]) if isinstance(r.get(k), float) else r[k])) for k in cols}
            )


def write_parquet(
    path: Path, rows: Sequence[dict[str, Any]], grid: Sequence[GridSpec], vary: Sequence[VarySpec]
) -> None:
    """runs.parquet: the rows of runs.csv with their types (:func:`auvctl.app.export.sweep_frame`)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from auvctl.app.export import sweep_frame

    df = sweep_frame(rows, row_columns(rows, grid, vary), [g.path for g in grid])
    pq.write_table(pa.Table.from_pandas(df, preserve_index=False), path)


def plot(path: Path, rows: Sequence[dict[str, Any]], title: str) -> None:
    """Histograms of the final |error| per position DOF, one colour per grid point (ok runs)."""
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
    fig.savefig(path, dpi=110)
    plt.close(fig)


def json_safe(obj: Any) -> Any:
    """Replace non-finite floats by None, recursively (JSON has no nan/inf)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    return obj


def dumps(obj: Any) -> str:
    return json.dumps(json_safe(obj), indent=2)


__all__ = ["dumps", "json_safe", "plot", "row_columns", "write_csv", "write_parquet"]
