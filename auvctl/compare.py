"""Comparing runs: several controllers on one scenario, or runs already recorded.

Two ways in, one result (:class:`Comparison`):

- :func:`run_controllers` runs each controller on the same loaded scenario, each into its own run
  directory ``DIR/<controller>/`` (via :func:`auvctl.runner.execute`), and takes the metrics from
  the in-memory trajectory;
- :func:`load_recorded` reads run directories written earlier and **recomputes** the metrics from
  each ``run.mcap`` (``run.json``'s metrics are not trusted: they may come from another version or
  another band); ``run.json`` gives only the status and message.

A run that diverged is compared like any other: its metrics are computed over the samples before
divergence (the finite prefix), and it is marked. Its values are never marked *better*: they
cover a shorter horizon than the runs that completed.

:func:`table_data` turns a comparison into rows of values with the better one(s) marked
(:func:`better`); :func:`comparison_json` is what ``compare.json`` holds.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from auvctl.dofs import DOFS, POSITIONS

# Statuses that are results (exit 0): the run reached its horizon, or it diverged honestly.
RESULT_STATUSES = ("ok", "diverged")

COMPLETED = "ok"


class CompareError(ValueError):
    """Bad input to a comparison (exit 2)."""


@dataclass
class RunRecord:
    """One run in a comparison, with the data its metrics were computed from."""

    label: str  # column title: the controller name, made unique if needed
    controller: str
    scenario_name: str
    status: str
    message: str
    run_dir: Path | None
    trajectory: Any  # a Trajectory (or an object with its arrays), all samples recorded
    metrics: dict[str, Any] | None  # tracking_metrics over ``metrics_samples`` samples
    metrics_source: str  # "memory" or "run.mcap"
    actuated: tuple[str, ...]
    duration: float | None  # the scenario's horizon [s]
    samples: int = 0
    metrics_samples: int = 0  # samples the metrics cover (the finite prefix)
    metrics_t_end: float | None = None
    scenario: dict[str, Any] | None = None  # resolved scenario (JSON form)

    @property
    def completed(self) -> bool:
        return self.status == COMPLETED

    def summary(self) -> dict[str, Any]:
        return {
            "label": self.label,
            "controller": self.controller,
            "scenario": self.scenario_name,
            "status": self.status,
            "message": self.message,
            "run_dir": str(self.run_dir) if self.run_dir else None,
            "samples": self.samples,
            "metrics_source": self.metrics_source,
            "metrics_samples": self.metrics_samples,
            "metrics_t_end": self.metrics_t_end,
            "duration": self.duration,
            "metrics": self.metrics,
        }


@dataclass
class Comparison:
    runs: list[RunRecord]
    band: float
    scenario_name: str  # the first run's scenario
    warnings: list[str] = field(default_factory=list)
    skipped: list[dict[str, str]] = field(default_factory=list)  # controllers that could not run

    @property
    def exit_code(self) -> int:
        """0 if every run completed or diverged; else the worst run's exit code (1 error, 130 interrupted)."""
        from auvctl.manifest import EXIT_CODES

        codes = [EXIT_CODES.get(r.status, 1) for r in self.runs if r.status not in RESULT_STATUSES]
        if not codes:
            return 0
        return 130 if 130 in codes else max(codes)


# ---------------------------------------------------------------------------------------------
# metrics over the finite prefix


def finite_prefix(traj) -> int:
    """Number of leading samples whose ``eta``, ``error`` and ``tau_cmd`` are all finite."""
    ok = np.ones(len(traj.t), dtype=bool)
    for name in ("eta", "error", "tau_cmd"):
        a = np.asarray(getattr(traj, name), dtype=float)
        ok &= np.all(np.isfinite(a), axis=1)
    ok &= np.isfinite(np.asarray(traj.t, dtype=float))
    bad = np.flatnonzero(~ok)
    return int(bad[0]) if bad.size else len(ok)


@dataclass
class _Arrays:
    t: np.ndarray
    eta: np.ndarray
    ref: np.ndarray
    error: np.ndarray
    tau_cmd: np.ndarray


def metrics_of(traj, band: float, actuated: Sequence[str]) -> tuple[dict[str, Any] | None, int]:
    """``tracking_metrics`` over the finite prefix of ``traj``; (None, k) if fewer than 2 samples."""
    from auvctl.metrics import tracking_metrics

    k = finite_prefix(traj)
    if k < 2:
        return None, k
    if k == len(traj.t):
        view = traj
    else:
        view = _Arrays(*(np.asarray(getattr(traj, n))[:k] for n in ("t", "eta", "ref", "error", "tau_cmd")))
    return tracking_metrics(view, band=band, actuated=actuated), k


def _record(
    label, controller, scenario_name, status, message, run_dir, traj, band, actuated, duration, source, scenario=None
) -> RunRecord:
    metrics, k = (None, 0) if traj is None else metrics_of(traj, band, actuated)
    return RunRecord(
        label=label,
        controller=controller,
        scenario_name=scenario_name,
        status=status,
        message=message,
        run_dir=run_dir,
        trajectory=traj,
        metrics=metrics,
        metrics_source=source,
        actuated=tuple(actuated),
        duration=duration,
        samples=0 if traj is None else len(traj.t),
        metrics_samples=k,
        metrics_t_end=float(traj.t[k - 1]) if traj is not None and k else None,
        scenario=scenario,
    )


# ---------------------------------------------------------------------------------------------
# running controllers


def default_controllers(scenario) -> list[str]:
    """The controllers a scenario configures, without ``openloop`` unless it is the only one."""
    names = list(scenario.controllers)
    closed = [n for n in names if n != "openloop"]
    return closed or names


def parse_controllers(text: str | None) -> list[str] | None:
    """``"a,b"`` -> ``["a", "b"]`` (order kept, duplicates refused); None stays None."""
    if text is None:
        return None
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise CompareError("--controllers: give at least one controller name, e.g. --controllers backstepping,hsmc")
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise CompareError(f"--controllers: {', '.join(dup)} given more than once")
    return names


def default_out(scenario_name: str, root: Path | None = None) -> Path:
    from auvctl.manifest import utc_stamp

    root = root or Path.cwd() / "logs"
    base = f"compare-{scenario_name}-{utc_stamp()}"
    candidate, i = root / base, 1
    while candidate.exists():
        i += 1
        candidate = root / f"{base}-{i}"
    return candidate


def prepare_out(out: Path | None, scenario_name: str, force: bool = False) -> Path:
    """The comparison directory: created; an existing non-empty one only with ``force``."""
    from auvctl.manifest import make_run_dir

    if out is None:
        out = default_out(scenario_name)
    return make_run_dir(out, out.name, force=force)


def run_controllers(
    loaded,
    controllers: Sequence[str] | None = None,
    out: Path | None = None,
    band: float = 0.02,
    force: bool = False,
    sinks=None,
    overlay: bool = True,
) -> tuple[Comparison, Path]:
    """Run each controller on ``loaded`` into ``out/<controller>/``; write the overlay and compare.json.

    ``controllers`` None: :func:`default_controllers`; a controller among those defaults whose
    preconditions fail for this scenario is skipped (recorded in ``skipped``, with the reason);
    one named explicitly that cannot run is bad input (:class:`ScenarioError`, exit 2), found
    before anything is written.
    """
    from auvctl.runner import SinkOptions, build, execute
    from auvctl.scenario import ScenarioError

    sc = loaded.scenario
    explicit = controllers is not None
    names = list(controllers) if explicit else default_controllers(sc)
    if not names:
        raise CompareError(
            f"scenario `{sc.name}` configures no controllers ([controllers.<name>] tables); "
            "name them with --controllers, e.g. --controllers backstepping,hsmc"
        )
    skipped: list[dict[str, str]] = []
    runnable = []
    for name in names:  # validate all before writing anything
        try:
            build(sc, name, loaded.file)
        except ScenarioError as exc:
            if explicit:
                raise
            skipped.append({"controller": name, "reason": str(exc)})
            continue
        runnable.append(name)
    if not runnable:
        raise CompareError(
            f"none of the controllers of scenario `{sc.name}` can run it: "
            + "; ".join(f"{s['controller']}: {s['reason']}" for s in skipped)
        )
    out_dir = prepare_out(out, sc.name, force=force)
    opts = sinks or SinkOptions()
    records = []
    for name in runnable:
        res = execute(loaded, name, out=out_dir / name, force=force, sinks=opts, metrics_band=band)
        m = res.manifest
        records.append(
            _record(
                name,
                name,
                sc.name,
                m["status"],
                m["message"],
                res.run_dir,
                res.trajectory,
                band,
                sc.actuated,
                sc.duration,
                "memory",
                m["scenario"],
            )
        )
    comp = Comparison(records, band, sc.name, skipped=skipped)
    for s in skipped:
        comp.warnings.append(f"skipped {s['controller']}: {s['reason']}")
    _add_warnings(comp)
    write_outputs(comp, out_dir, overlay=overlay and opts.rerun)
    return comp, out_dir


# ---------------------------------------------------------------------------------------------
# recorded runs


def is_run_dir(path: Path) -> bool:
    return Path(path).is_dir() and (Path(path) / "run.json").is_file()


def trajectory_from_mcap(data: dict[str, Any]):
    """A :class:`~auvctl.sim.trajectory.Trajectory` from :func:`auvctl.sinks.readers.read_mcap`'s dict.

    Arrays the MCAP does not hold (``ref_dot``, ``ref_ddot``; ``nu`` if absent) are NaN; a file
    without the actuator output (one written before actuators existed) has ``tau_act = tau_cmd``
    and no current.
    """
    from auvctl.sim.trajectory import Trajectory

    t = np.asarray(data["t"], dtype=float)
    n = t.size

    def arr(name):
        a = data.get(name)
        if a is None:
            return np.full((n, 4), np.nan)
        return np.asarray(a, dtype=float).reshape(n, 4)

    status = data.get("status")
    if isinstance(status, dict):
        status, message = status.get("status", "unknown"), status.get("message", "")
    else:
        message = data.get("message", "")
    info = data.get("info") or {}
    info = {k: np.asarray(v, dtype=float).reshape(n, -1) for k, v in info.items() if np.size(v) and np.shape(v)[0] == n}
    tau_cmd = arr("tau_cmd")
    tau_act = arr("tau_act") if data.get("tau_act") is not None else tau_cmd
    current = (
        np.asarray(data["current"], dtype=float).reshape(n, 2) if data.get("current") is not None else np.zeros((n, 2))
    )
    return Trajectory(
        start=0,
        t=t,
        eta=arr("eta"),
        nu=arr("nu"),
        ref=arr("ref"),
        ref_dot=arr("ref_dot"),
        ref_ddot=arr("ref_ddot"),
        error=arr("error"),
        tau_cmd=tau_cmd,
        tau_act=tau_act,
        tau_dist=arr("tau_dist"),
        tau=arr("tau"),
        current=current,
        info=info,
        status=str(status or "unknown"),
        t_end=float(t[-1]) if n else 0.0,
        message=str(message or ""),
    )


def load_run(run_dir: Path, band: float = 0.02, label: str | None = None) -> RunRecord:
    """One recorded run: status from run.json, arrays and metrics from run.mcap."""
    from auvctl.manifest import read_manifest

    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise CompareError(f"{run_dir}: not a directory (expected a run directory with run.json and run.mcap)")
    try:
        manifest = read_manifest(run_dir)
    except FileNotFoundError:
        raise CompareError(f"{run_dir}: no run.json; not a run directory") from None
    except (OSError, ValueError) as exc:
        raise CompareError(f"{run_dir}/run.json: cannot read it ({exc})") from None
    mcap_path = run_dir / "run.mcap"
    if not mcap_path.is_file():
        raise CompareError(f"{run_dir}: no run.mcap (metrics are recomputed from it; was the run made with --no-mcap?)")
    from auvctl.sinks.readers import read_mcap

    try:
        data = read_mcap(mcap_path)
    except Exception as exc:
        raise CompareError(f"{mcap_path}: cannot read it ({type(exc).__name__}: {exc})") from None
    traj = trajectory_from_mcap(data)
    if len(traj.t) == 0:
        raise CompareError(f"{mcap_path}: holds no samples")
    sc = manifest.get("scenario") or {}
    ctrl = (manifest.get("controller") or {}).get("name", "?")
    actuated = (manifest.get("split") or {}).get("actuated") or sc.get("actuated") or _meta_actuated(data)
    log_every = _meta(data).get("log_every")
    rec = _record(
        label or ctrl,
        ctrl,
        sc.get("name", "?"),
        manifest.get("status", "unknown"),
        manifest.get("message", ""),
        run_dir,
        traj,
        band,
        actuated,
        sc.get("duration"),
        "run.mcap",
        sc or None,
    )
    if log_every not in (None, 1, "1"):
        rec.message = (
            rec.message + "; " if rec.message else ""
        ) + f"run.mcap logged every {log_every} steps: metrics from the logged samples"
    return rec


def _meta(data) -> dict:
    md = data.get("metadata") or {}
    run = md.get("run") if isinstance(md, dict) else None
    return run if isinstance(run, dict) else {}


def _meta_actuated(data) -> list[str]:
    act = _meta(data).get("actuated")
    if isinstance(act, str):
        import json

        try:
            act = json.loads(act)
        except ValueError:
            act = [a.strip() for a in act.split(",") if a.strip()]
    return list(act or ())


def unique_labels(names: Sequence[str]) -> list[str]:
    """Controller names as column labels: repeated names get ``#2``, ``#3``..."""
    seen: dict[str, int] = {}
    out = []
    for n in names:
        seen[n] = seen.get(n, 0) + 1
        out.append(n if seen[n] == 1 else f"{n}#{seen[n]}")
    return out


def load_recorded(run_dirs: Sequence[Path], band: float = 0.02) -> Comparison:
    """Recorded runs, metrics recomputed from their run.mcap (see module docstring)."""
    if not run_dirs:
        raise CompareError("no run directories given")
    records = [load_run(Path(d), band) for d in run_dirs]
    for r, lab in zip(records, unique_labels([r.controller for r in records])):
        r.label = lab
    comp = Comparison(records, band, records[0].scenario_name)
    _add_warnings(comp)
    return comp


def _add_warnings(comp: Comparison) -> None:
    names = sorted({r.scenario_name for r in comp.runs})
    if len(names) > 1:
        comp.warnings.append(
            f"the runs are of different scenarios ({', '.join(names)}): the figures are compared as they are, "
            "but they answer different questions"
        )
    else:
        scs = [r.scenario for r in comp.runs if r.scenario]
        if scs and any(s != scs[0] for s in scs[1:]):
            comp.warnings.append(f"the runs of `{names[0]}` differ in their resolved scenario (overrides?)")
    for r in comp.runs:
        if r.status != COMPLETED:
            upto = f" (metrics over t <= {r.metrics_t_end:.6g} s)" if r.metrics_t_end is not None else " (no metrics)"
            comp.warnings.append(f"{r.label}: {r.status}{upto}" + (f": {r.message}" if r.message else ""))


def comparison_from_trajectories(
    runs: Sequence[tuple[str, Any]],
    band: float = 0.02,
    actuated: Sequence[str] = ("surge", "sway"),
    scenario_name: str = "?",
) -> Comparison:
    """A comparison of in-memory trajectories (for tests and notebooks)."""
    recs = [
        _record(
            lab,
            lab,
            scenario_name,
            getattr(tr, "status", "ok"),
            getattr(tr, "message", ""),
            None,
            tr,
            band,
            actuated,
            None,
            "memory",
        )
        for lab, tr in runs
    ]
    comp = Comparison(recs, band, scenario_name)
    _add_warnings(comp)
    return comp


# ---------------------------------------------------------------------------------------------
# the table


@dataclass(frozen=True)
class Row:
    key: str  # dotted path into the metrics dict, e.g. "dofs.x.settling_time"
    label: str
    unit: str
    lower_is_better: bool = True


def rows_for(actuated_sets: Sequence[Sequence[str]]) -> list[Row]:
    """The compared figures: per position axis, the 3D/mean errors, the effort per actuated input."""
    rows: list[Row] = []
    units = {"x": "m", "y": "m", "z": "m", "psi": "rad"}
    for p in POSITIONS:
        u = units[p]
        rows += [
            Row(f"dofs.{p}.settling_time", f"{p} settling time", "s"),
            Row(f"dofs.{p}.overshoot", f"{p} overshoot", "%"),
            Row(f"dofs.{p}.iae", f"{p} IAE", f"{u} s"),
            Row(f"dofs.{p}.rmse", f"{p} RMS error", u),
            Row(f"dofs.{p}.max_abs_error", f"{p} max |error|", u),
            Row(f"dofs.{p}.final_abs_error", f"{p} final |error|", u),
        ]
    rows += [
        Row("position_error_3d.mean", "3D error mean", "m"),
        Row("position_error_3d.max", "3D error max", "m"),
        Row("position_error_3d.final", "3D error final", "m"),
        Row("average_abs_error.mean", "mean of (|ex|+|ey|+|ez|)/3 (Fig. 17)", "m"),
    ]
    act = [d for d in DOFS if any(d in a for a in actuated_sets)]
    for d in act:
        u = "N m" if d == "yaw" else "N"
        rows += [
            Row(f"control.{d}.int_tau_sq", f"{d} int tau^2", f"{u}^2 s"),
            Row(f"control.{d}.max_abs_tau", f"{d} max |tau|", u),
            Row(f"control.{d}.total_variation", f"{d} total variation", u),
        ]
    return rows


def lookup(metrics: dict | None, key: str):
    node: Any = metrics
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    if isinstance(node, bool) or not isinstance(node, (int, float)):
        return None
    return float(node) if math.isfinite(node) else None


def better(
    values: Sequence[float | None], lower_is_better: bool = True, eligible: Sequence[bool] | None = None
) -> list[int]:
    """Indices of the better value(s) of one row.

    Lower is better (errors, times, overshoot, effort) unless ``lower_is_better`` is False.
    ``None`` (not settled, undefined) is worse than any number. Ties are all marked. Nothing is
    marked when fewer than two values are compared, or when none is a number. ``eligible``
    (default: all) excludes values from the choice, e.g. those of runs that did not complete.
    """
    eligible = [True] * len(values) if eligible is None else list(eligible)
    if len(values) != len(eligible):
        raise ValueError("values and eligible differ in length")
    if len(values) < 2:
        return []
    cand = [(i, v) for i, (v, ok) in enumerate(zip(values, eligible)) if ok and v is not None]
    if not cand:
        return []
    sign = 1.0 if lower_is_better else -1.0
    best = min(sign * v for _, v in cand)
    marked = [i for i, v in cand if sign * v == best]
    # all values equal (and none worse through None/ineligibility): no "better" one
    if len(marked) == len(values):
        return []
    return marked


def format_row(values: Sequence[float | None], best: Sequence[int], digits: int = 4, max_digits: int = 8) -> list[str]:
    """Values as text with ``digits`` significant digits, more (up to ``max_digits``) when a marked
    value would otherwise print the same as an unmarked one; ``None`` as ``-``."""

    def fmt(d):
        return ["-" if v is None else f"{v:.{d}g}" for v in values]

    d = digits
    texts = fmt(d)
    while d < max_digits:
        marked = {texts[i] for i in best}
        others = {texts[i] for i in range(len(values)) if i not in best and values[i] is not None}
        if not (marked & others):
            break
        d += 1
        texts = fmt(d)
    return texts


def table_data(comp: Comparison) -> dict[str, Any]:
    """Rows of values per run with the better ones marked (JSON-serialisable)."""
    runs = comp.runs
    eligible = [r.completed for r in runs]
    rows = []
    for row in rows_for([r.actuated for r in runs]):
        values = [lookup(r.metrics, row.key) for r in runs]
        if all(v is None for v in values) and not row.key.startswith("dofs."):
            continue
        rows.append(
            {
                "key": row.key,
                "label": row.label,
                "unit": row.unit,
                "lower_is_better": row.lower_is_better,
                "values": values,
                "best": better(values, row.lower_is_better, eligible),
            }
        )
    return {
        "columns": [r.label for r in runs],
        "status": [r.status for r in runs],
        "eligible": eligible,
        "metrics_t_end": [r.metrics_t_end for r in runs],
        "rows": rows,
    }


def comparison_json(comp: Comparison, out_dir: Path | None = None, files: dict | None = None) -> dict[str, Any]:
    from auvctl.manifest import software, utc_iso

    return {
        "kind": "auvctl.compare",
        "created_utc": utc_iso(),
        "scenario": comp.scenario_name,
        "scenarios": sorted({r.scenario_name for r in comp.runs}),
        "band": comp.band,
        "out_dir": str(out_dir) if out_dir else None,
        "exit_code": comp.exit_code,
        "warnings": list(comp.warnings),
        "skipped": list(comp.skipped),
        "runs": [r.summary() for r in comp.runs],
        "table": table_data(comp),
        "files": files or {},
        "software": software(),
    }


def write_outputs(comp: Comparison, out_dir: Path, overlay: bool = True) -> dict[str, Any]:
    """Write ``compare.rrd`` (when ``overlay``) and ``compare.json`` into ``out_dir``."""
    from auvctl.manifest import write_json_atomic

    files: dict[str, Any] = {}
    if overlay:
        trajs = [(r.label, r.trajectory) for r in comp.runs if r.trajectory is not None and len(r.trajectory.t)]
        if trajs:
            try:
                from auvctl.sinks.overlay import write_overlay

                write_overlay(out_dir / "compare.rrd", trajs)
                files["compare.rrd"] = {"path": "compare.rrd", "bytes": (out_dir / "compare.rrd").stat().st_size}
            except ImportError as exc:
                comp.warnings.append(f"compare.rrd not written: the overlay writer is not available ({exc})")
            except Exception as exc:
                comp.warnings.append(f"compare.rrd not written: {type(exc).__name__}: {exc}")
                warnings.warn(f"compare.rrd not written: {exc}", stacklevel=2)
    data = comparison_json(comp, out_dir, files)
    write_json_atomic(out_dir / "compare.json", data)
    data["files"]["compare.json"] = {"path": "compare.json"}
    return data
