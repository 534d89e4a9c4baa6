"""Running a league: the cells in order, each tuned then evaluated, finished cells kept (docs/league.md).

The league directory ``out`` holds ``plan.json`` (the suite and the seed, written first: ``--resume``
must be given the same), ``cells/<scenario>__<controller>/`` (the study ``study.db``, tune's files,
and ``cell.json`` once the cell is evaluated: a cell with a ``cell.json`` is finished and never run
again), then the league's files (:mod:`auvctl.app.league.outputs`). A stop asked between batches
(:func:`run_league`'s ``should_stop``) leaves the finished cells and the told trials; the league's
files are written from what is finished, status ``interrupted``.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from auvctl.app.league.protocol import Cell, evaluate_gains, prepare_cell, tune_cell
from auvctl.app.league.suite import Suite
from auvctl.scenario.errors import ScenarioError

PLAN = "plan.json"
CELL = "cell.json"
# Rough cost of one simulated step [s] on this 2-core machine, for the dry run's estimate. The compiled laws:
# the standard league's cells (cell.json timing, `auvctl league standard`): case 1 12-13 s for 192 runs of
# 10,000 steps with the study's writes (6.5e-6 s a step); the 8-thruster BlueROV2 34 s (1.8e-5 s a step: the
# allocation QP each step, PART_STEP_COST_S). NMPC from `auvctl.run(SCENARIO, "nmpc", overrides=["duration=5"])`:
# 0.7-1.2 s for 500 steps (a solve every 0.1 s). Other controllers: hsmc's.
STEP_COST_S = {"openloop": 5e-6, "backstepping": 5e-6, "hsmc": 5e-6, "nmpc": 2e-3}
PART_STEP_COST_S = 1.6e-6  # per thruster per step: (1.8e-5 - 5e-6) / 8


class LeagueError(ScenarioError):
    """The league cannot start as asked (exit 2): an --out of another league, --resume mismatch."""


@dataclass
class League:
    """A league run: the cells (scenarios outer, controllers inner) and what is finished.

    ``seed`` seeds every cell's sampler and the bootstrap; ``interrupted``: stopped before every
    cell was finished; ``timing`` holds wall times (not part of the result).
    """

    suite: Suite
    suite_file: Path
    seed: int
    out: Path
    cells: list[Cell]
    finished: dict[str, dict[str, Any]] = field(default_factory=dict)  # cell key -> cell.json
    interrupted: bool = False
    resumed: int = 0  # cells found finished
    timing: dict[str, Any] = field(default_factory=dict)


def plan_document(suite: Suite, seed: int) -> dict[str, Any]:
    """What plan.json holds: every field of the suite, and the league's seed."""
    return {"suite": suite.model_dump(mode="json"), "seed": int(seed)}


def _comparable(plan: dict[str, Any]) -> dict[str, Any]:
    """A plan without what cannot change a result (the suite's description)."""
    suite = {k: v for k, v in plan.get("suite", {}).items() if k != "description"}
    return {**plan, "suite": suite}


def claim(out: Path, suite: Suite, seed: int, resume: bool, write: bool = True) -> None:
    """Check ``out`` (empty or absent; with ``resume``, holding this suite and seed), then (``write``)
    create it and write plan.json."""
    from auvctl.app.files import write_json_atomic

    plan = out / PLAN
    if plan.exists():
        old = json.loads(plan.read_text(encoding="utf-8"))
        if not resume:
            raise LeagueError(
                f"{out} already holds a league (its {PLAN}); give --resume to finish it, or another --out",
                field="--out",
            )
        if _comparable(old) != _comparable(plan_document(suite, seed)):
            diff = sorted(
                k for k in old.get("suite", {}) if old["suite"].get(k) != suite.model_dump(mode="json").get(k)
            )
            what = ", ".join(diff + (["--seed"] if old.get("seed") != seed else [])) or "the plan"
            raise LeagueError(
                f"--resume: {out} holds a league of another suite or seed ({what} differ); give the same suite and "
                "--seed, or another --out",
                field="--resume",
            )
        return
    if out.exists() and any(out.iterdir()):
        raise LeagueError(f"{out} exists and is not a league directory (no {PLAN}); give another --out", field="--out")
    if write:
        out.mkdir(parents=True, exist_ok=True)
        write_json_atomic(plan, plan_document(suite, seed))


def prepare_league(
    suite: Suite, suite_file: Path, out: Path, seed: int, dask: str | None = None, claim_dir: bool = True,
    resume: bool = False,
) -> League:  # fmt: skip
    """Check every cell (a cell the controller cannot enter keeps the reason) and claim ``out``.

    ``claim_dir`` False is a dry run (nothing written); with ``resume``, ``out`` may hold this league
    already.
    """
    if claim_dir:
        claim(out, suite, seed, resume, write=False)  # refused before any study is opened
    cells = [prepare_cell(suite, c, s, seed, out, dask) for s in suite.scenarios for c in suite.controllers]
    named: dict[str, str] = {}
    for c in cells:  # two files of one scenario name would share a cell directory
        if c.name and named.setdefault(c.name, c.scenario) != c.scenario:
            raise LeagueError(
                f"{suite_file}: scenarios {named[c.name]!r} and {c.scenario!r} are both named `{c.name}`; a league "
                "keeps each scenario's cells under its name: give them different names",
                field="scenarios",
            )
    if claim_dir:
        claim(out, suite, seed, resume)
    return League(suite, suite_file, seed, out, cells)


def estimate(league: League) -> dict[str, Any]:
    """The plan of a dry run: ``cells`` (each entered or why not, its runs and steps, an estimate [s]),
    ``runs``, ``estimate_s``: steps x :data:`STEP_COST_S` per run plus the study's writes; numba
    compiling is not counted.
    """
    s = league.suite
    per_cell = s.trials * len(s.train_seeds) + len(s.eval_seeds)
    rows, total = [], 0.0
    for c in league.cells:
        runs = (per_cell if c.setup is not None else len(s.eval_seeds)) if c.entered else 0
        cost = c.steps * (STEP_COST_S.get(c.controller, STEP_COST_S["hsmc"]) + PART_STEP_COST_S * c.parts) * runs
        cost += 0.1 * s.trials if c.setup is not None else 0.0  # SQLite writes, about 0.07 s a trial (docs/tune.md)
        total += cost
        rows.append({
            "scenario": c.scenario, "controller": c.controller, "entered": c.entered, "reason": c.reason,
            "runs": runs, "steps_per_run": c.steps, "estimate_s": round(cost, 1), "note": c.note,
        })  # fmt: skip
    return {"cells": rows, "runs": sum(r["runs"] for r in rows), "estimate_s": round(total, 1)}


def _write_cell(league: League, cell: Cell, result: dict[str, Any], tune_s: float, t0: float) -> dict[str, Any]:
    """Write the cell's cell.json: the cell, its ``result`` (status, trials, axes, objective, best, eval,
    files) and its timing (the evaluation timed from ``t0``); returns its content."""
    from auvctl.app.files import write_json_atomic
    from auvctl.app.sweep.files import json_safe

    doc = {"scenario": cell.name, "scenario_arg": cell.scenario, "controller": cell.controller, **result}
    doc["timing"] = {"tune_s": round(tune_s, 3), "eval_s": round(time.perf_counter() - t0, 3)}
    d = league.out / "cells" / cell.key
    d.mkdir(parents=True, exist_ok=True)
    write_json_atomic(d / CELL, json_safe(doc))
    return doc


def _finish_cell(league: League, cell: Cell, tuned, client, command: list[str]) -> dict[str, Any]:
    """Write the cell's tune files, evaluate its best gains, write cell.json; returns it."""
    from auvctl.app.manifest import utc_iso
    from auvctl.app.tune.outputs import TUNE_FILES, best_trial, write_all

    d = league.out / "cells" / cell.key
    for name in TUNE_FILES:  # a cell killed while writing: its files are redone
        (d / name).unlink(missing_ok=True)
    write_all(d, tuned.result, command, utc_iso(), plots=False)
    best = best_trial(tuned.result)
    objective = cell.setup.objectives[0]
    t0 = time.perf_counter()
    if best is None:
        status, summary = "failed", None
        rows = [
            {"seed": dr.seed, "draws": dict(dr.values), "finished": False, "status": "no tuned gains"}
            for dr in cell.eval_problem.draws
        ]
    else:
        rows = evaluate_gains(cell.eval_problem, cell.setup.space.gains(best.params), objective, client)
        status = "ok"
        summary = {
            "trial": best.number,
            "value": best.value,
            "params": cell.setup.space.tuned_gains(best.params),
            "start": bool(best.user_attrs.get("start")),
        }
    result = {
        "status": status,
        "trials": tuned.trials,
        "axes": cell.setup.axes,
        "objective": objective.text(),
        "best": summary,
        "eval": rows,
        "files": {"best_toml": "best.toml" if best is not None else None, "study": "study.db"},
    }
    return _write_cell(league, cell, result, sum(tuned.batches), t0)


def _finish_untuned(league: League, cell: Cell, client) -> dict[str, Any]:
    """Evaluate an untuned cell's scenario gains and write its cell.json."""
    from auvctl.app.tune.objective import Objective

    objective = Objective.parse(league.suite.objective)
    t0 = time.perf_counter()
    rows = evaluate_gains(cell.eval_problem, cell.fixed or {}, objective, client)
    result = {
        "status": "ok", "trials": 0, "axes": list(cell.eval_problem.axes), "objective": objective.text(),
        "best": {"trial": None, "value": None, "params": {}, "start": True, "note": cell.note},
        "eval": rows, "files": {"best_toml": None, "study": None},
    }  # fmt: skip
    return _write_cell(league, cell, result, 0.0, t0)


def run_league(
    league: League,
    should_stop: Callable[[], bool] = lambda: False,
    scoring: Callable[[bool], None] = lambda on: None,
    on_cell: Callable[[Cell, dict[str, Any] | None], None] | None = None,
    dask: str | None = None,
    command: list[str] | None = None,
) -> League:
    """Tune and evaluate every entered cell not yet finished, in order; stop between batches when asked.

    ``should_stop`` is polled before each batch (a signal); ``scoring`` is tune's hook (a second
    signal may interrupt a batch only while it is scored); ``on_cell(cell, cell_json)`` is called
    after each cell run; with ``dask`` the evaluation runs there too; ``command`` goes to tune.json.
    """
    from auvctl.app.executor import executor

    t0 = time.perf_counter()
    with executor(None, dask) as ex:
        for cell in league.cells:
            if not cell.entered:
                continue
            done = league.out / "cells" / cell.key / CELL
            if done.is_file():
                league.finished[cell.key] = json.loads(done.read_text(encoding="utf-8"))
                league.resumed += 1
                continue
            if should_stop():
                league.interrupted = True
                break
            if cell.setup is None:  # nothing to tune: the scenario's gains
                league.finished[cell.key] = _finish_untuned(league, cell, ex.client)
                continue
            tuned = tune_cell(cell, should_stop, scoring)
            if tuned.interrupted:
                league.interrupted = True
                break
            league.finished[cell.key] = _finish_cell(league, cell, tuned, ex.client, command or [])
            if on_cell is not None:
                on_cell(cell, league.finished[cell.key])
    league.timing["wall_time_s"] = round(time.perf_counter() - t0, 3)
    return league


__all__ = ["League", "LeagueError", "estimate", "plan_document", "prepare_league", "run_league"]
