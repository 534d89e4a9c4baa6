"""A sweep's statistics: per grid point, counts by status, divergence rate, and each metric's
mean, std and 5/50/95th percentiles over the runs that reached the horizon."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from auvctl.app.sweep.specs import GridSpec, VarySpec
from auvctl.vocab import Status

STATUSES = (Status.OK.value, Status.DIVERGED.value, Status.INVALID.value, Status.ERROR.value)


ID_COLUMNS = ("run", "grid_point", "draw", "seed", "noise_seed")
STATE_COLUMNS = ("status", "t_end", "samples", "message")


def metric_columns(rows: Sequence[dict[str, Any]], specs_columns: Sequence[str]) -> list[str]:
    """The keys of the rows not an identification, state or ``--grid``/``--vary`` column, in the order first met."""
    skip = set(ID_COLUMNS) | set(STATE_COLUMNS) | set(specs_columns)
    cols: list[str] = []
    for r in rows:
        for k in r:
            if k not in skip and k not in cols:
                cols.append(k)
    return cols


def _stats(values: list[float]) -> dict[str, float | None]:
    if not values:
        return dict.fromkeys(("mean", "std", "p5", "p50", "p95"), None) | {"n": 0}
    a = np.asarray(values, dtype=float)
    p5, p50, p95 = np.percentile(a, [5, 50, 95])
    return {
        "n": int(a.size),
        "mean": float(a.mean()),
        "std": float(a.std(ddof=1)) if a.size > 1 else 0.0,
        "p5": float(p5),
        "p50": float(p50),
        "p95": float(p95),
    }


def summarize(rows: Sequence[dict[str, Any]], grid: Sequence[GridSpec], vary: Sequence[VarySpec]) -> dict[str, Any]:
    """summary.json: per grid point, run counts by status, divergence rate, statistics of every metric.

    Statistics are over the runs that reached the horizon (status ok); the divergence rate is
    diverged / (ok + diverged) (invalid draws are counted apart; None when no run was simulated).
    ``groups``, one per grid point in ascending order, hold ``grid_point``, ``grid`` (path -> TOML
    text), ``runs``, ``counts``, ``divergence_rate``, ``divergence_time`` (statistics of ``t_end``
    [s] of the diverged runs) and ``metrics``: per metric ``n``, ``mean``, ``std`` (ddof = 1; 0 for
    one value), ``p5``, ``p50``, ``p95`` over its finite values (``n`` 0, the rest None, for none).
    """
    cols = metric_columns(rows, [g.path for g in grid] + [v.path for v in vary])
    groups: dict[int, list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault(r["grid_point"], []).append(r)
    out = []
    for g, rs in sorted(groups.items()):
        counts = {s: sum(1 for r in rs if r["status"] == s) for s in STATUSES}
        simulated = counts["ok"] + counts["diverged"]
        ok = [r for r in rs if r["status"] == "ok"]
        metrics = {}
        for c in cols:
            vals = [float(r[c]) for r in ok if r.get(c) is not None and math.isfinite(float(r[c]))]
            metrics[c] = _stats(vals)
        diverged_t = [float(r["t_end"]) for r in rs if r["status"] == "diverged"]
        out.append(
            {
                "grid_point": g,
                "grid": {spec.path: rs[0].get(spec.path) for spec in grid},
                "runs": len(rs),
                "counts": counts,
                "divergence_rate": counts["diverged"] / simulated if simulated else None,
                "divergence_time": _stats(diverged_t),
                "metrics": metrics,
            }
        )
    return {"statistics_over": "runs with status ok", "groups": out}


__all__ = ["ID_COLUMNS", "STATE_COLUMNS", "STATUSES", "metric_columns", "summarize"]
