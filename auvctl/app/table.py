"""A run's samples as one table (a ``pandas.DataFrame``), and a sweep's rows as another.

The table is *tidy*: one row per sample, one column per column of a channel of
:data:`~auvctl.sim.trajectory.CHANNELS`, named ``<channel>.<label>`` (``eta.x``, ``nu.r``,
``tau_cmd.surge``, ``current.y``), after the time ``t``. The channels are
:data:`TABLE_CHANNELS`: the state, the reference, the error, the four forces and the current,
everything ``run.mcap`` records. ``ref_dot`` and ``ref_ddot`` (the reference's analytic
derivatives) are not in the log files, so a run read back from its directory does not have
them; a run held in memory gives them on request. Units come from ``CHANNELS``, in
``DataFrame.attrs["units"]`` (the files of :mod:`auvctl.app.export` keep them). Numbers are
float64.

A sweep's rows (``runs.csv``) are :func:`sweep_frame`'s table, one row per run, typed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from auvctl.model.parts import UNITS as PART_UNITS
from auvctl.sim.trajectory import CHANNELS, Trajectory

TABLE_CHANNELS: tuple[str, ...] = ("eta", "nu", "ref", "error", "tau_cmd", "tau_act", "tau_dist", "tau", "current")
NOT_LOGGED = ("ref_dot", "ref_ddot")  # in memory only: run.mcap does not record them


def column_name(channel: str, label: str) -> str:
    """The table's name for one column of a channel, e.g. ``column_name("eta", "x") == "eta.x"``."""
    return f"{channel}.{label}"


def units(channels: Sequence[str] = TABLE_CHANNELS) -> dict[str, str]:
    """Column name -> unit for the table of ``channels``, in table order (``t`` first, in seconds).

    Raises ValueError for a name that is not a channel of :data:`~auvctl.sim.trajectory.CHANNELS`.
    """
    out = {"t": "s"}
    for name in channels:
        if name not in CHANNELS:
            raise ValueError(f"no channel {name!r}; channels: {', '.join(CHANNELS)}")
        ch = CHANNELS[name]
        out.update({column_name(name, lab): unit for lab, unit in zip(ch.labels, ch.units)})
    return out


def _part_columns(traj: Trajectory, cols: dict[str, np.ndarray], unit: dict[str, str]) -> None:
    """Add ``thrust.<name>`` [N] and ``actuator.<name>`` (the part's unit) per part of the vehicle."""
    for j, part in enumerate(traj.parts):
        cols[f"thrust.{part.name}"], unit[f"thrust.{part.name}"] = np.asarray(traj.thrust[:, j], np.float64), "N"
    for j, part in enumerate(traj.parts):
        key = f"actuator.{part.name}"
        cols[key], unit[key] = np.asarray(traj.actuator[:, j], np.float64), PART_UNITS[part.kind]


def frame(
    traj: Trajectory | None,
    channels: Sequence[str] = TABLE_CHANNELS,
    info: bool = False,
    meta: Mapping[str, Any] | None = None,
) -> Any:
    """The tidy table of a trajectory (see the module docstring) as a ``pandas.DataFrame``.

    ``traj`` None gives the columns and no row (a run that recorded no sample). ``info`` adds the
    controller's diagnostics as ``info.<name>.<label>`` columns (unit ``""``: docs/equations.md
    defines each); ``meta`` is stored as ``attrs["run"]`` (JSON-serialisable: it goes into Parquet
    files too). On a vehicle with parts, ``thrust.<name>`` [N] and ``actuator.<name>`` follow.
    """
    import pandas as pd

    unit = units(channels)
    n = 0 if traj is None else len(traj.t)
    cols: dict[str, np.ndarray] = {"t": np.empty(0) if traj is None else np.asarray(traj.t, dtype=np.float64)}
    for name in channels:
        a = np.empty((0, len(CHANNELS[name].labels))) if traj is None else np.asarray(getattr(traj, name), np.float64)
        for j, lab in enumerate(CHANNELS[name].labels):
            cols[column_name(name, lab)] = a[:, j]
    if info and traj is not None:
        for name, labels in traj.info_labels.items():
            a = np.asarray(traj.info[name], dtype=np.float64).reshape(n, -1)
            for j, lab in enumerate(labels):
                key = f"info.{name}.{lab}"
                cols[key], unit[key] = a[:, j], ""
    if traj is not None:
        _part_columns(traj, cols, unit)
    df = pd.DataFrame(cols)
    df.attrs["units"] = unit
    if meta is not None:
        df.attrs["run"] = dict(meta)
    return df


def run_meta(manifest: Mapping[str, Any], source: str) -> dict[str, Any]:
    """What a table records of its run (its ``attrs["run"]``): id, scenario, controller, status,
    message (from ``run.json``; a missing field gives None), and ``source``, where the samples were read from.
    """
    return {
        "run_id": manifest.get("run_id"),
        "scenario": (manifest.get("scenario") or {}).get("name"),
        "controller": (manifest.get("controller") or {}).get("name"),
        "status": manifest.get("status"),
        "message": manifest.get("message", ""),
        "source": source,
    }


_INT_COLUMNS = ("run", "grid_point", "draw", "seed", "samples")
_TEXT_COLUMNS = ("status", "message")


def sweep_frame(rows: Sequence[Mapping[str, Any]], columns: Sequence[str], grid: Sequence[str] = ()) -> Any:
    """A sweep's rows (one per run, as in ``runs.csv``) as a typed ``pandas.DataFrame``.

    ``run``, ``grid_point``, ``draw``, ``seed``, ``samples`` are int64; ``noise_seed`` Int64
    (missing: the scenario's own seed); ``status``, ``message`` text; a ``grid`` column holds each
    value's TOML text, read back as numbers when every value of it is one (else kept as text);
    every other column float64, NaN where a row has no value.
    """
    import pandas as pd

    from auvctl.scenario.loading import parse_value

    data: dict[str, Any] = {}
    for c in columns:
        values = [r.get(c) for r in rows]
        if c in _INT_COLUMNS:
            data[c] = np.array(values, dtype=np.int64)
        elif c == "noise_seed":
            data[c] = pd.array(values, dtype="Int64")
        elif c in _TEXT_COLUMNS:
            data[c] = ["" if v is None else str(v) for v in values]
        elif c in grid:
            parsed = [parse_value(str(v)) for v in values]
            numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in parsed)
            data[c] = np.array(parsed, dtype=np.float64) if numeric else [str(v) for v in values]
        else:
            try:
                data[c] = np.array([np.nan if v is None else float(v) for v in values], dtype=np.float64)
            except (TypeError, ValueError):
                data[c] = [None if v is None else str(v) for v in values]
    return pd.DataFrame(data, columns=list(columns))


__all__ = ["NOT_LOGGED", "TABLE_CHANNELS", "column_name", "frame", "run_meta", "sweep_frame", "units"]
