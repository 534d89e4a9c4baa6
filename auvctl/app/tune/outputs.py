"""What a tune call leaves in its directory: tune.json, trials.csv, best.toml and the figures.

- ``tune.json``: the settings, the axes used (and why the others were left out), the space, the
  draws, the starting and the best gains with their objective values, trial counts by state,
  versions, times;
- ``trials.csv``: one row per trial of the study (this call's and earlier ones'), floats by repr;
- ``best.toml``: the scenario file with the best gains written in (:mod:`auvctl.app.tune.best_toml`);
- ``history.png``: objective value per trial and the best so far; ``pareto.png`` (two objectives):
  every finished trial and the Pareto front, the gains of best.toml marked.

For two objectives "best" is one point of the Pareto front: the one nearest the front's utopia
point once each objective is scaled to [0, 1] over the front (:func:`compromise`); every trial
of the front is listed in tune.json and flagged in trials.csv.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

from auvctl.app.tune.tuner import TuneResult
from auvctl.safeio import create_new, save_figure
from auvctl.vocab import Status

STATE_NAMES = ("COMPLETE", "PRUNED", "FAIL", "RUNNING", "WAITING")
# Every name a tune directory may hold (what --force may replace).
TUNE_FILES = ("tune.json", "trials.csv", "trials.parquet", "best.toml", "history.png", "pareto.png")


def _f(x: Any) -> Any:
    return x if not isinstance(x, float) or math.isfinite(x) else None


def _score(t) -> dict[str, Any]:
    """A trial's ``score`` user attribute ({} for a pruned or failed trial)."""
    return t.user_attrs.get("score") or {}


def complete_trials(study) -> list:
    """The study's COMPLETE trials, in order."""
    from optuna.trial import TrialState

    return list(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))


def compromise(front: list) -> Any:
    """The trial of the Pareto front ``front`` nearest the utopia point (see the module docstring).

    Parameters
    ----------
    front : list of optuna.trial.FrozenTrial
        The front's trials (``study.best_trials``), each with one value per objective.

    Returns
    -------
    FrozenTrial or None
        The trial of least Euclidean distance to the utopia point, each objective scaled to
        [0, 1] over the front (an objective constant over the front counts 0); a tie goes to the
        lower trial number. None for an empty front.
    """
    if not front:
        return None
    n = len(front[0].values)
    lo = [min(t.values[i] for t in front) for i in range(n)]
    hi = [max(t.values[i] for t in front) for i in range(n)]

    def dist(t) -> tuple[float, int]:
        z = [(t.values[i] - lo[i]) / (hi[i] - lo[i]) if hi[i] > lo[i] else 0.0 for i in range(n)]
        return math.sqrt(sum(v * v for v in z)), t.number

    return min(front, key=dist)


def best_trial(result: TuneResult):
    """The trial whose gains best.toml holds (None when no trial completed).

    Parameters
    ----------
    result : TuneResult
        The tune call (its study holds the trials of earlier calls too).

    Returns
    -------
    FrozenTrial or None
        One objective: the study's best trial; two: :func:`compromise` of the Pareto front.
        It may be a penalised trial, when no candidate finished every draw.
    """
    study = result.study
    if not complete_trials(study):
        return None
    if len(result.setup.objectives) == 1:
        return study.best_trial
    return compromise(list(study.best_trials))


def _trial_summary(result: TuneResult, t) -> dict[str, Any]:
    space = result.setup.space
    return {
        "trial": t.number,
        "values": [_f(v) for v in t.values] if t.values else None,
        "gains": space.tuned_gains(t.params),
        "terms": {k: _f(v) for k, v in _score(t).items() if k in ("tracking", "effort", "chattering")},
        "failed_draws": _score(t).get("failed_draws", 0),
    }


def manifest(result: TuneResult, command: list[str], started: str, finished: str, files: list[str]) -> dict[str, Any]:
    """The content of tune.json (JSON-ready).

    Parameters
    ----------
    result : TuneResult
        The tune call.
    command : list of str
        The command line (``sys.argv``).
    started, finished : str
        The call's start and end times, ISO 8601 UTC (:func:`~auvctl.app.manifest.utc_iso`).
    files : list of str
        Names of the files written into the tune directory.

    Returns
    -------
    dict of str to Any
        Status (``ok`` or ``interrupted``), settings, axes, space, draws, the starting and best
        trials, trial counts, executor, versions and times; for two objectives the Pareto front;
        ``warnings`` when the best trial failed a draw or a finished value comes within a factor
        10 of the penalty.
    """
    from importlib.metadata import PackageNotFoundError, version

    from auvctl.app.manifest import software

    setup, s, study = result.setup, result.setup.settings, result.study
    trials = study.get_trials(deepcopy=False)
    counts = {name: sum(1 for t in trials if t.state.name == name) for name in STATE_NAMES}
    this_call = trials[result.n_before :]
    best = best_trial(result)
    start = next((t for t in trials if t.user_attrs.get("start")), None)
    versions = software()
    for pkg in ("optuna", "cmaes", "tomlkit"):
        try:
            versions[pkg] = version(pkg)
        except PackageNotFoundError:
            versions[pkg] = "not installed"
    out: dict[str, Any] = {
        "kind": "tune",
        "status": (Status.INTERRUPTED if result.interrupted else Status.OK).value,
        "command": command,
        "scenario": setup.loaded.scenario.name,
        "scenario_file": str(setup.loaded.file) if setup.loaded.file else None,
        "overrides": list(setup.loaded.overrides),
        "controller": s.controller,
        "settings": {
            "trials_asked": s.trials,
            "seed": s.seed,
            "sampler": setup.sampler.value,
            "sampler_seed": result.sampler_seed,
            "nsga2_population": result.population if setup.sampler.value == "nsga2" else None,
            "batch": s.batch,
            "objectives": [o.text() for o in setup.objectives],
            "aggregate": setup.aggregate.text(),
            "penalty": s.penalty,
            "robust": [v.text() for v in setup.robust],
            "draws": len(setup.problem.draws),
            "distribution": s.distribution,
            "model": setup.problem.model.value,
            "storage": s.storage,
            "study": setup.study_name,
        },
        "axes": {"used": setup.axes, "left_out": setup.left_out, "from": setup.axes_source},
        "inputs": list(setup.problem.actuated),
        "space": setup.space.describe(),
        "draws": [
            {"draw": d.index, "seed": d.seed, "values": d.values, "noise_seed": d.noise_seed}
            for d in setup.problem.draws
        ],
        "start": {"trial": None, "note": setup.start_note}
        if start is None
        else {**_trial_summary(result, start), "state": start.state.name, "clipped": start.user_attrs.get("clipped")},
        "best": None if best is None else _trial_summary(result, best),
        "trials": {
            "this_call": len(this_call),
            "in_study": len(trials),
            "before_this_call": result.n_before,
            "by_state": counts,
            "trials_with_failed_draws": sum(1 for t in trials if _score(t).get("failed_draws")),
            "failed_draws": sum(int(_score(t).get("failed_draws") or 0) for t in trials),
        },
        "executor": result.executor,
        "software": versions,
        "started_utc": started,
        "finished_utc": finished,
        "wall_time_s": round(result.wall_time_s, 4),
        "files": files,
    }
    if len(setup.objectives) == 2:
        out["pareto_front"] = [_trial_summary(result, t) for t in sorted(study.best_trials, key=lambda t: t.number)]
    warnings = []
    if best is not None and _score(best).get("failed_draws"):
        warnings.append(
            f"the best trial ({best.number}) failed on {_score(best)['failed_draws']} of {_score(best)['draws']} "
            "draw(s): no candidate finished every draw, so best.toml holds gains that diverge"
        )
    finite = [v for t in complete_trials(study) for v in t.values if v < s.penalty]
    if finite and max(finite) > s.penalty / 10:
        warnings.append(
            f"a finished trial scored {max(finite):.4g}, within a factor 10 of --penalty {s.penalty:g}: raise "
            "--penalty so that a failed draw still costs more than any finished one"
        )
    if warnings:
        out["warnings"] = warnings
    return out


def trials_table(result: TuneResult) -> tuple[list[str], list[list[Any]]]:
    """The columns and rows of trials.csv and trials.parquet: one row per trial (see the module
    docstring); None where a value does not apply.

    Parameters
    ----------
    result : TuneResult
        The tune call; every trial of its study is a row, earlier calls' included.

    Returns
    -------
    columns : list of str
        ``trial``, ``state``, ``value`` (or ``value_0``, ``value_1`` and ``pareto``), ``start``,
        one per dimension of the space, the terms aggregated over the finished draws
        (``tracking``, ``effort``, ``chattering``), ``draws``, ``failed_draws``, ``reason``.
    rows : list of list
        One per trial, in trial order, matching ``columns``.
    """
    setup, study = result.setup, result.study
    dims = [d.name for d in setup.space.dimensions]
    n_obj = len(setup.objectives)
    value_cols = ["value"] if n_obj == 1 else [f"value_{i}" for i in range(n_obj)]
    front = {t.number for t in study.best_trials} if n_obj == 2 and complete_trials(study) else set()
    cols = ["trial", "state", *value_cols, *(["pareto"] if n_obj == 2 else [])]
    cols += ["start", *dims, "tracking", "effort", "chattering", "draws", "failed_draws", "reason"]
    rows = []
    for t in study.get_trials(deepcopy=False):
        terms = _score(t)
        values = list(t.values) if t.values else [None] * n_obj
        row: list[Any] = [t.number, t.state.name.lower(), *values]
        if n_obj == 2:
            row.append(t.number in front)
        row.append(bool(t.user_attrs.get("start")))
        row += [t.params.get(d) for d in dims]
        row += [terms.get(k) for k in ("tracking", "effort", "chattering")]
        row += [terms.get("draws"), terms.get("failed_draws"), t.user_attrs.get("reason", "")]
        rows.append(row)
    return cols, rows


def write_trials_csv(path: Path, result: TuneResult) -> None:
    """trials.csv: one row per trial (:func:`trials_table`); floats written exactly (``repr``).

    Parameters
    ----------
    path : Path
        The file to create (it must not exist: never overwritten, never through a link).
    result : TuneResult
        The tune call whose study is written.
    """
    cols, rows = trials_table(result)
    with create_new(path, "w") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(cols)
        for row in rows:
            w.writerow(["" if v is None else (repr(v) if isinstance(v, float) else v) for v in row])


def write_trials_parquet(path: Path, result: TuneResult) -> None:
    """trials.parquet: the rows of trials.csv with their types (numbers float64, flags bool,
    missing values null), for pandas and polars.

    Parameters
    ----------
    path : Path
        The file to create (it must not exist: never overwritten, never through a link).
    result : TuneResult
        The tune call whose study is written.
    """
    import pandas as pd
    import pyarrow as pa
    import pyarrow.parquet as pq

    cols, rows = trials_table(result)
    df = pd.DataFrame(rows, columns=cols)
    for c in ("trial", "draws", "failed_draws"):
        df[c] = df[c].astype("Int64")
    with create_new(path) as fh:
        pq.write_table(pa.Table.from_pandas(df, preserve_index=False), fh)


def plot_history(path: Path, result: TuneResult) -> None:
    """history.png: each objective's value per trial (failed draws marked) and its best so far.

    A trial scored at or above the penalty (a draw failed) is drawn as a vertical line, not a
    point; the axis is logarithmic when every other value is positive.

    Parameters
    ----------
    path : Path
        The PNG to write.
    result : TuneResult
        The tune call; its study's COMPLETE trials are plotted, one panel per objective.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    setup, penalty = result.setup, result.setup.settings.penalty
    done = complete_trials(result.study)
    n_obj = len(setup.objectives)
    fig, axes = plt.subplots(1, n_obj, figsize=(6.4 * n_obj, 3.8), squeeze=False)
    for i, ax in enumerate(axes[0]):
        xs = [t.number for t in done]
        ys = [t.values[i] for t in done]
        ok = [(x, y) for x, y in zip(xs, ys) if y < penalty]
        bad = [x for x, y in zip(xs, ys) if y >= penalty]
        if ok:
            ax.plot(*zip(*ok), ".", color="0.6", label="trial")
            best, bx, by = math.inf, [], []
            for x, y in ok:
                best = min(best, y)
                bx.append(x)
                by.append(best)
            ax.step(bx, by, where="post", color="C0", label="best so far")
            if min(y for _, y in ok) > 0:
                ax.set_yscale("log")
        for x in bad:
            ax.axvline(x, color="C3", alpha=0.25, lw=0.8)
        if bad:
            ax.plot([], [], color="C3", alpha=0.5, label="a draw failed (penalised)")
        ax.set_xlabel("trial")
        ax.set_ylabel(setup.objectives[i].text())
        ax.legend(fontsize="small")
    fig.suptitle(f"{setup.loaded.scenario.name} x {setup.settings.controller}: tune history", fontsize="medium")
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def plot_pareto(path: Path, result: TuneResult) -> None:
    """pareto.png: the finished trials of a two-objective study, its Pareto front, best.toml's point.

    Trials with a value at or above the penalty (a draw failed) are left out.

    Parameters
    ----------
    path : Path
        The PNG to write.
    result : TuneResult
        The tune call, of two objectives.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    setup, penalty = result.setup, result.setup.settings.penalty
    done = [t for t in complete_trials(result.study) if max(t.values) < penalty]
    front = sorted((t for t in result.study.best_trials if max(t.values) < penalty), key=lambda t: t.values[0])
    chosen = best_trial(result)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    if done:
        ax.plot([t.values[0] for t in done], [t.values[1] for t in done], ".", color="0.7", label="trial")
    if front:
        ax.plot([t.values[0] for t in front], [t.values[1] for t in front], "o-", color="C0", label="Pareto front")
    if chosen is not None and max(chosen.values) < penalty:
        ax.plot(
            [chosen.values[0]], [chosen.values[1]], "*", ms=14, color="C3", label=f"best.toml (trial {chosen.number})"
        )
    if done and min(min(t.values) for t in done) > 0:
        ax.set_xscale("log")
        ax.set_yscale("log")
    ax.set_xlabel(setup.objectives[0].text())
    ax.set_ylabel(setup.objectives[1].text())
    ax.legend(fontsize="small")
    ax.set_title(f"{setup.loaded.scenario.name} x {setup.settings.controller}: Pareto front", fontsize="medium")
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def write_all(out: Path, result: TuneResult, command: list[str], started: str, plots: bool = True) -> list[str]:
    """Write every file of the tune directory ``out``; returns their names (tune.json last).

    Parameters
    ----------
    out : Path
        The tune directory, claimed (:func:`~auvctl.app.files.output_dir`).
    result : TuneResult
        The tune call.
    command : list of str
        The command line, recorded in tune.json.
    started : str
        The call's start time, ISO 8601 UTC.
    plots : bool
        Draw history.png (and pareto.png for two objectives) when some trial completed.

    Returns
    -------
    list of str
        ``trials.csv``, ``trials.parquet``, ``best.toml`` (when a trial completed), the figures,
        ``tune.json``.
    """
    from auvctl.app.files import write_json_atomic
    from auvctl.app.manifest import utc_iso
    from auvctl.app.sweep.files import json_safe
    from auvctl.app.tune.best_toml import write_best

    files = ["trials.csv", "trials.parquet"]
    write_trials_csv(out / "trials.csv", result)
    write_trials_parquet(out / "trials.parquet", result)
    best = best_trial(result)
    if best is not None:
        write_best(out / "best.toml", result, best)
        files.append("best.toml")
    if plots and complete_trials(result.study):
        plot_history(out / "history.png", result)
        files.append("history.png")
        if len(result.setup.objectives) == 2:
            plot_pareto(out / "pareto.png", result)
            files.append("pareto.png")
    files.append("tune.json")
    write_json_atomic(out / "tune.json", json_safe(manifest(result, command, started, utc_iso(), files)))
    return files


__all__ = [
    "TUNE_FILES",
    "best_trial",
    "compromise",
    "manifest",
    "plot_history",
    "plot_pareto",
    "trials_table",
    "write_all",
    "write_trials_csv",
    "write_trials_parquet",
]
