"""What a tune call leaves in its directory (docs/tune.md, "Outputs"): tune.json; trials.csv and
trials.parquet from ``study.trials_dataframe()``; best.toml (:mod:`auvctl.app.tune.best_toml`);
history.png and pareto.png from ``optuna.visualization.matplotlib``. For two objectives "best" is the
Pareto front's point nearest its utopia point, each objective scaled to [0, 1] over the front.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any

from auvctl.app.tune.objective import Term
from auvctl.app.tune.study import STALE_ATTR
from auvctl.app.tune.tuner import TuneResult
from auvctl.safeio import create_new, save_figure
from auvctl.vocab import Status

STATE_NAMES = ("COMPLETE", "PRUNED", "FAIL", "RUNNING", "WAITING")
# Every name a tune directory may hold (what --force may replace).
TUNE_FILES = ("tune.json", "trials.csv", "trials.parquet", "best.toml", "history.png", "pareto.png")
TERMS = tuple(t.value for t in Term)


def _score(t) -> dict[str, Any]:
    """A trial's ``score`` user attribute ({} for a pruned or failed trial)."""
    return t.user_attrs.get("score") or {}


def complete_trials(study) -> list:
    """The study's COMPLETE trials, in order."""
    from optuna.trial import TrialState

    return list(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))


def compromise(front: list) -> Any:
    """The trial of ``front`` nearest the utopia point, each objective scaled to [0, 1] over the front
    (a constant one counts 0; a tie goes to the lower number); None for an empty front."""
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
    """The trial best.toml holds: the best of the trials whose every draw finished (two objectives:
    :func:`compromise` of their front); None when no candidate succeeded (then no best.toml)."""
    study = result.study
    ok = [t for t in complete_trials(study) if not _score(t).get("failed_draws")]
    if not ok:
        return None
    if len(result.setup.objectives) == 1:
        return min(ok, key=lambda t: (t.value, t.number))
    return compromise([t for t in study.best_trials if not _score(t).get("failed_draws")] or ok)


def status(result: TuneResult) -> tuple[Status, int]:
    """tune.json's status and the exit code: interrupted 130; failed (no candidate finished every
    draw) 1, or 3 when every run of the study diverged; else ok 0."""
    if result.interrupted:
        return Status.INTERRUPTED, 130
    if best_trial(result) is not None:
        return Status.OK, 0
    scores = [_score(t) for t in complete_trials(result.study)]
    runs = sum(int(sc.get("draws") or 0) for sc in scores)
    all_diverged = runs > 0 and runs == sum(int(sc.get("diverged_draws") or 0) for sc in scores)
    return Status.FAILED, 3 if all_diverged and len(scores) == len(result.study.trials) else 1


def _summary(result: TuneResult, t) -> dict[str, Any]:
    """A trial in tune.json: number, values, tuned gains, terms, failed draws."""
    return {
        "trial": t.number,
        "values": t.values,
        "gains": result.setup.space.tuned_gains(t.params),
        "terms": {k: v for k, v in _score(t).items() if k in TERMS},
        "failed_draws": _score(t).get("failed_draws", 0),
    }


def manifest(result: TuneResult, command: list[str], started: str, finished: str, files: list[str]) -> dict[str, Any]:
    """The content of tune.json (docs/tune.md, "Outputs"; non-finite floats made None by write_all)."""
    from auvctl.app.manifest import software

    setup, s, study = result.setup, result.setup.settings, result.study
    trials = study.get_trials(deepcopy=False)
    best = best_trial(result)
    start = next((t for t in trials if t.user_attrs.get("start")), None)
    out: dict[str, Any] = {
        "kind": "tune",
        "status": status(result)[0].value,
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
            "distribution": str(s.distribution),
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
        else {**_summary(result, start), "state": start.state.name, "clipped": start.user_attrs.get("clipped")},
        "best": None if best is None else _summary(result, best),
        "trials": {
            "this_call": len(trials) - result.n_before,
            "in_study": len(trials),
            "before_this_call": result.n_before,
            "by_state": {name: sum(1 for t in trials if t.state.name == name) for name in STATE_NAMES},
            "trials_with_failed_draws": sum(1 for t in trials if _score(t).get("failed_draws")),
            "failed_draws": sum(int(_score(t).get("failed_draws") or 0) for t in trials),
        },
        "executor": result.executor,
        "software": software("cmaes", "tomlkit"),  # optuna's among them
        "started_utc": started,
        "finished_utc": finished,
        "wall_time_s": round(result.wall_time_s, 4),
        "files": files,
    }
    if len(setup.objectives) == 2:
        out["pareto_front"] = [_summary(result, t) for t in sorted(study.best_trials, key=lambda t: t.number)]
    warns = []
    failing = sum(1 for t in complete_trials(study) if _score(t).get("failed_draws"))
    if failing:
        warns.append(f"{failing} trial(s) failed on some draw (penalised; their reasons are in trials.csv)")
    finite = [v for t in complete_trials(study) for v in t.values if v < s.penalty]
    if finite and max(finite) > s.penalty / 10:
        warns.append(
            f"a finished trial scored {max(finite):.4g}, within a factor 10 of --penalty {s.penalty:g}: raise "
            "--penalty so that a failed draw still costs more than any finished one"
        )
    if warns:
        out["warnings"] = warns
    return out


def trials_frame(result: TuneResult):
    """trials.csv's table: ``study.trials_dataframe()``, its columns those of docs/tune.md (``trial``,
    ``state``, ``value`` or ``value_0``, ``value_1``, ``pareto``, ``start``, the dimensions, the terms,
    ``draws``, ``failed_draws``, ``reason``), nullable integers, nulls where a value does not apply."""
    import pandas as pd

    setup, study = result.setup, result.study
    n_obj, dims = len(setup.objectives), [d.name for d in setup.space.dimensions]
    attrs = ("number", "value", "params", "user_attrs", "state")
    df = study.trials_dataframe(attrs=attrs, multi_index=False)
    values = ["value"] if n_obj == 1 else [f"value_{i}" for i in range(n_obj)]
    df = df.rename(columns={"number": "trial", **{f"values_{i}": f"value_{i}" for i in range(n_obj)}})
    df = df.rename(columns={f"params_{d}": d for d in dims})
    trials = study.get_trials(deepcopy=False)
    score = pd.DataFrame([_score(t) for t in trials], index=df.index, columns=[*TERMS, "draws", "failed_draws"])
    df = pd.concat([df, score], axis=1)
    df["state"] = [t.state.name.lower() for t in trials]
    df["start"] = [bool(t.user_attrs.get("start")) for t in trials]
    stale = study.user_attrs.get(STALE_ATTR) or {}  # trials a killed call left running: why they failed
    df["reason"] = [t.user_attrs.get("reason") or stale.get(str(t.number), "") for t in trials]
    if n_obj == 2:
        front = {t.number for t in study.best_trials} if complete_trials(study) else set()
        df["pareto"] = [t.number in front for t in trials]
    cols = ["trial", "state", *values, *(["pareto"] if n_obj == 2 else []), "start", *dims, *TERMS]
    df = df.reindex(columns=[*cols, "draws", "failed_draws", "reason"])
    ints = dict.fromkeys(["trial", "draws", "failed_draws"], "Int64")  # nullable integers
    return df.astype(ints | dict.fromkeys([*values, *TERMS], "float64"))


def _save(ax, path: Path) -> str:
    """Save the axes' figure as ``path`` and close it; returns the file's name."""
    import matplotlib.pyplot as plt

    fig = ax.get_figure(root=True)
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path.name


def _plots(out: Path, result: TuneResult) -> list[str]:
    """history.png (and pareto.png for two objectives) through optuna.visualization.matplotlib."""
    import matplotlib

    matplotlib.use("Agg")
    import optuna
    from optuna.trial import TrialState, create_trial
    from optuna.visualization import matplotlib as ovm

    setup, study, penalty = result.setup, result.study, result.setup.settings.penalty
    names = [o.text() for o in setup.objectives]
    trials = study.get_trials(deepcopy=False)
    title = f"{setup.loaded.scenario.name} x {setup.settings.controller}"
    files = []
    with warnings.catch_warnings(), matplotlib.rc_context():  # Optuna's ggplot style stays inside
        warnings.simplefilter("ignore")  # ExperimentalWarning
        views = [optuna.create_study(study_name=name) for name in names]  # one per objective, numbers kept
        for i, view in enumerate(views):
            fail = create_trial(state=TrialState.FAIL)
            view.add_trials([create_trial(value=t.values[i]) if t.values else fail for t in trials])
        ax = ovm.plot_optimization_history(
            views if len(views) > 1 else views[0], target_name="objective" if len(names) > 1 else names[0]
        )
        done = complete_trials(study)
        if any(max(t.values) >= penalty for t in done):
            ax.axhline(penalty, color="tab:red", alpha=0.5, lw=0.8, label="penalty: a draw failed")
            ax.legend(fontsize="small")
        if done and min(min(t.values) for t in done) > 0:
            ax.set_yscale("log")
        ax.set_title(f"{title}: tune history", fontsize="medium")
        files.append(_save(ax, out / "history.png"))
        if len(names) == 2:
            ok = [t for t in done if max(t.values) < penalty]
            view = optuna.create_study(directions=["minimize"] * 2)
            view.add_trials(ok)
            ax = ovm.plot_pareto_front(view, target_names=names)
            chosen = best_trial(result)
            if chosen is not None and max(chosen.values) < penalty:
                ax.plot(
                    *chosen.values, "*", ms=16, color="gold", mec="black", label=f"best.toml (trial {chosen.number})"
                )
                ax.legend(fontsize="small")
            if ok and min(min(t.values) for t in ok) > 0:
                ax.set_xscale("log")
                ax.set_yscale("log")
            ax.set_title(f"{title}: Pareto front", fontsize="medium")
            files.append(_save(ax, out / "pareto.png"))
    return files


def write_all(out: Path, result: TuneResult, command: list[str], started: str, plots: bool = True) -> list[str]:
    """Write every file of the claimed tune directory ``out`` (the figures when ``plots`` and some trial
    completed; ``command`` and the ISO UTC time ``started`` go into tune.json); their names, tune.json last."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from auvctl.app.files import write_json_atomic
    from auvctl.app.manifest import utc_iso
    from auvctl.app.sweep.files import json_safe
    from auvctl.app.tune.best_toml import write_best

    df = trials_frame(result)
    with create_new(out / "trials.csv", "w") as fh:
        df.to_csv(fh, index=False, lineterminator="\n")
    with create_new(out / "trials.parquet") as fh:
        pq.write_table(pa.Table.from_pandas(df, preserve_index=False), fh)
    files = ["trials.csv", "trials.parquet"]
    best = best_trial(result)
    if best is not None:
        write_best(out / "best.toml", result, best)
        files.append("best.toml")
    if plots and complete_trials(result.study):
        files += _plots(out, result)
    files.append("tune.json")
    write_json_atomic(out / "tune.json", json_safe(manifest(result, command, started, utc_iso(), files)))
    return files


__all__ = ["TUNE_FILES", "write_all"]
