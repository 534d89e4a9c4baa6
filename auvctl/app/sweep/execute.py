"""Executing a sweep's runs: chunk by chunk, locally or on Dask, measured where they ran.

:func:`run_chunk` is the one function a chunk runs (locally, or as a Dask task): it builds each
run's scenario from the nominal document and the run's overrides (a drawn run is validated like
a file; an invalid draw becomes a row with its reason), simulates the chunk as one batch and
measures every run on its thread. Rows hold the run's identification, status, t_end, message
and metrics; never wall times, so they are the same wherever they were computed.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import partial
from typing import Any

from auvctl.app.sweep.plan import SweepRun
from auvctl.dofs import POSITIONS
from auvctl.metrics.defaults import DEFAULT_BAND
from auvctl.scenario.errors import ScenarioError


def _measure(traj, actuated: Sequence[str], band: float, limits, mission=None) -> dict[str, Any]:
    """:func:`_metric_row`, a failure recorded in the row (``metrics_error``) instead of raised."""
    try:
        return _metric_row(traj, actuated, band, limits, mission)
    except Exception as exc:
        return {"metrics_error": f"metrics failed: {exc}"}


def _mission_of(plan) -> tuple | None:
    """A plan's (waypoints, switch radius), what its path metrics need; None without a mission."""
    m = plan.scenario.mission
    return None if m is None else (tuple(tuple(w) for w in m.waypoints), m.switch_radius)


def _metric_row(traj, actuated: Sequence[str], band: float, limits=None, mission=None) -> dict[str, float | None]:
    """Flatten tracking_metrics to CSV columns (with the actuator figures when ``limits``, and a
    mission's path figures, docs/metrics.md section 6, when ``mission`` = (waypoints, switch radius))."""
    from auvctl.metrics import tracking_metrics

    row: dict[str, float | None] = {}
    if traj is None or len(traj.t) < 2:
        return row
    m = tracking_metrics(traj, band=band, actuated=actuated, limits=limits)
    for p in POSITIONS:
        d = m["dofs"][p]
        row[f"{p}_iae"] = d["iae"]
        row[f"{p}_settling_time"] = d["settling_time"]
        row[f"{p}_overshoot"] = d["overshoot"]
    row["e3d_rms"] = m["position_error_3d"]["rms"]
    row["e3d_final"] = m["position_error_3d"]["final"]
    for dof, c in m["control"].items():
        row[f"{dof}_int_tau_sq"] = c["int_tau_sq"]
        row[f"{dof}_max_abs_tau"] = c["max_abs_tau"]
        for key, value in (c.get("actuator") or {}).items():
            if key != "max":
                row[f"{dof}_{key}"] = value
    if mission is not None and "mission" in traj.info:
        from auvctl.metrics.paths import path_metrics

        pm = path_metrics(traj.t, traj.eta, traj.nu, traj.tau_act, traj.info["mission"][:, 0], *mission)
        for key in ("cross_track_rms", "cross_track_max", "waypoints_reached", "time_to_complete"):
            row[key] = pm[key]
        row["completed"] = float(pm["completed"])
        row["mission_energy"] = pm["energy"]
    return row


def _light(final, mx, rms) -> dict[str, float]:
    row = {}
    for i, p in enumerate(POSITIONS):
        row[f"{p}_final"] = float(final[i])
        row[f"{p}_max"] = float(mx[i])
        row[f"{p}_rms"] = float(rms[i])
    return row


def run_chunk(
    nominal_doc: dict[str, Any],
    controller: str,
    specs: Sequence[dict[str, Any]],
    metrics: str = "full",
    band: float = DEFAULT_BAND,
    threads: int | None = None,
) -> list[dict[str, Any]]:
    """Build, simulate and measure a chunk of runs; one result row per spec (the Dask task).

    ``specs`` are :class:`~auvctl.app.sweep.plan.SweepRun` as dicts (plain data, cheap to ship).
    ``metrics="light"`` keeps only the per-position final, max and RMS error every row has. Rows,
    in the order of ``specs``, hold the run's identification, grid and drawn values, ``status``,
    ``t_end`` [s], ``samples``, ``message``, ``<pos>_final``/``_max``/``_rms`` (|error| [m], psi
    [rad]) and the metrics; never wall times, so they are the same wherever they were computed.
    A draw that does not validate or build is ``invalid`` (``t_end`` None, 0 samples, the reason
    as ``message``); a metric that fails leaves its reason in ``message``.
    """
    from auvctl.app.plan import build
    from auvctl.scenario.loading import from_document
    from auvctl.sim.batch import simulate_batch

    rows: list[dict[str, Any]] = []
    plans, where = [], []
    for d in specs:
        spec = SweepRun(**d)
        row: dict[str, Any] = {
            "run": spec.run,
            "grid_point": spec.grid_point,
            "draw": spec.draw,
            "seed": spec.seed,
            "noise_seed": spec.noise_seed,
            **spec.grid,
            **spec.drawn,
            "status": "invalid",
            "t_end": None,
            "samples": 0,
            "message": "",
        }
        rows.append(row)
        try:
            sc = from_document(nominal_doc, overrides=spec.overrides())
            p = build(sc, controller)
        except ScenarioError as exc:
            row["message"] = str(exc).replace("\n", " ")
            continue
        plans.append(p)
        where.append(len(rows) - 1)
    if not plans:
        return rows
    # the metrics need each run's actuated DOFs, actuator limits and mission, which a --vary/--grid of
    # `actuated` or `actuators.*` changes from run to run: one batch per distinct pair (usually one)
    groups: dict[tuple[str, str, str], list[int]] = {}
    for j, p in enumerate(plans):
        key = (repr(p.split.actuated), repr(p.limits), repr(_mission_of(p)))
        groups.setdefault(key, []).append(j)
    for members in groups.values():
        first = plans[members[0]]
        measure = partial(
            _measure,
            actuated=first.split.actuated,
            band=band,
            limits=first.limits,
            mission=_mission_of(first),
        )
        res = simulate_batch(
            [plans[j].spec for j in members], threads=threads, reduce=measure if metrics == "full" else None
        )
        for k, j in enumerate(members):
            row = rows[where[j]]
            row.update(
                status=str(res.status[k].value),
                t_end=float(res.t_end[k]),
                samples=int(res.samples[k]),
                message=res.message[k],
            )
            row.update(_light(res.final_abs_error[k], res.max_abs_error[k], res.rms_error[k]))
            extra = dict(res.rows[k]) if res.rows else {}
            err = extra.pop("metrics_error", None)
            row.update(extra)
            if err:
                row["message"] = (row["message"] + "; " + err).strip("; ")
    return rows


__all__ = ["run_chunk"]
