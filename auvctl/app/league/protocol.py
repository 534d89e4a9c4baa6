"""The league's protocol for one (controller, scenario) cell (docs/league.md, "The protocol").

**Draws from seeds.** Seed ``s`` of the suite is one draw: each ``[vary]`` field drawn from
``numpy.random.default_rng(s)`` in the file's order, uniform in ``[nominal - h, nominal + h)`` (``h``
the spread, relative or absolute, as ``auvctl sweep --vary`` draws a run from its run seed), and the
noise seed ``noise.seed = s``. A draw depends on its seed and the scenario only, so every controller
meets the same draws (common random numbers): differences between controllers are paired.

**Tuning.** The cell is ``auvctl tune``'s study (:func:`auvctl.app.tune.tuner.prepare`, ``run``) with
the training draws in place of ``--robust``'s, stored in SQLite under the league's directory, run one
batch per call of :func:`~auvctl.app.tune.tuner.run`: each call reopens the study and seeds its
sampler with ``SeedSequence([seed, trials so far])`` (tune's rule for a continued study), so a league
stopped between batches and resumed asks the same trials as one never stopped. Trial 0 is the
scenario's own gains. **Evaluation.** The best trial's gains (tune's choice: the best whose every
draw finished) are run on the evaluation draws, and measured with tune's terms.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from auvctl.app.league.suite import Suite
from auvctl.scenario.errors import ScenarioError

# Units of the figures (tune's terms, docs/tune.md "The objectives"; rms_error = sqrt(tracking)).
UNITS = {
    "objective": "weighted sum of the terms (the suite's objective)",
    "tracking": "m^2 (rad^2 for psi): mean over the horizon of the summed squared errors",
    "rms_error": "m (rad for psi): sqrt(tracking)",
    "effort": "N^2 ((N m)^2 for yaw): mean squared command, the energy proxy",
    "chattering": "N/s (N m/s for yaw): total variation of the command per second",
}
FIGURES = tuple(UNITS)


def seed_draws(nominal_doc: dict[str, Any], seeds: Sequence[int], vary_options: Sequence[str]) -> list[Any]:
    """One tune Draw per seed (see the module docstring): ``default_rng(seed)`` draws the ``[vary]``
    fields in order, uniformly within the spread; ``noise.seed = seed``.
    """
    from auvctl.app.sweep.specs import VarySpec, resolve_vary
    from auvctl.app.tune.evaluate import Draw

    specs = resolve_vary([VarySpec.parse(t) for t in vary_options], nominal_doc)
    out = []
    for i, s in enumerate(seeds):
        rng = np.random.default_rng(int(s))  # as sweep draws run d from its run seed (auvctl/app/sweep/plan.py)
        values = {v.path: float(v.nominal + v.half_width * rng.uniform(-1.0, 1.0)) for v in specs}
        out.append(Draw(i, int(s), values, int(s)))
    return out


@dataclass
class Cell:
    """One (controller, scenario) cell.

    ``setup`` is tune's checked call with the training draws and ``eval_problem`` the same problem
    with the evaluation draws (both None when the controller cannot enter: ``reason`` says why).
    ``parts``: thrusters of the plant (each step then solves the allocation QP); ``fixed``: the
    scenario's gains of a controller with nothing to tune (it enters untuned, 0 trials, ``note``
    says so).
    """

    controller: str
    scenario: str  # as the suite names it
    name: str = ""  # the scenario's own name
    setup: Any = None
    eval_problem: Any = None
    reason: str = ""
    storage: str = ""
    steps: int = 0  # RK4 steps per run
    parts: int = 0
    fixed: dict[str, Any] | None = None
    note: str = ""

    @property
    def key(self) -> str:
        """The cell's directory name, ``<scenario>__<controller>``."""
        return f"{self.name or Path(self.scenario).stem}__{self.controller}"

    @property
    def entered(self) -> bool:
        """Whether the controller can enter the scenario (tuned, or untuned with its scenario's gains)."""
        return self.setup is not None or self.fixed is not None


def _refused(cell: Cell, exc: Exception) -> Cell:
    """The cell kept out: a ScenarioError in one line (without the option tune blames it on), anything
    else a failure of auvctl's own to prepare the cell (a bug to report, not the controller's refusal)."""
    if isinstance(exc, ScenarioError):
        cell.reason = " ".join((exc.detail if getattr(exc, "detail", "") else str(exc)).split())
    else:
        what = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
        cell.reason = f"auvctl failed to prepare the cell ({what}): a bug to report"
    return cell


def prepare_cell(suite: Suite, controller: str, scenario: str, seed: int, out: Path, dask: str | None) -> Cell:
    """Check a cell and build its tune Setup (training draws, study in ``out/cells/<key>/study.db``,
    sampler seeded by ``seed``) and its evaluation Problem; a cell the controller cannot enter keeps
    the reason instead.
    """
    from auvctl.app.plan import build_controller
    from auvctl.app.tune import study as st
    from auvctl.app.tune.evaluate import Evaluator
    from auvctl.app.tune.settings import TuneSettings
    from auvctl.app.tune.space import SpaceError
    from auvctl.app.tune.tuner import prepare
    from auvctl.controllers import names

    cell = Cell(controller, scenario)
    if controller not in names():
        cell.reason = f"no controller named `{controller}` is installed (available: {', '.join(names())})"
        return cell
    settings = TuneSettings(
        scenario, controller, trials=suite.trials, seed=seed, objectives=(suite.objective,), batch=suite.batch,
        overrides=tuple(suite.overrides), dask=dask,
    )  # fmt: skip
    try:
        setup = prepare(settings)  # no storage yet: the draws are replaced below, then the study checked
        sc, vehicle, split = setup.evaluator.nominal
        cell.parts = len(vehicle.parts)
        cell.name = sc.name
        build_controller(sc, controller, split)  # the controller's preconditions on this split
        doc = setup.problem.nominal_doc
        train = seed_draws(doc, suite.train_seeds, suite.vary_options())
        evals = seed_draws(doc, suite.eval_seeds, suite.vary_options())
        problem = replace(setup.problem, draws=(*train,))
        setup.problem, setup.evaluator = problem, Evaluator(problem)
        cell.eval_problem = replace(setup.problem, draws=(*evals,))
        Evaluator(cell.eval_problem)  # an evaluation draw that does not validate: refused now
    except SpaceError as exc:  # every gain held (openloop's force): it enters untuned, with the scenario's gains
        return _untuned(cell, suite, settings) if exc.detail.startswith("nothing to tune") else _refused(cell, exc)
    except Exception as exc:  # a bug below the league (e.g. in the analysis): the cell is out, the league goes on
        return _refused(cell, exc)
    from auvctl.app.sweep.specs import VarySpec, resolve_vary

    setup.robust = resolve_vary([VarySpec.parse(t) for t in suite.vary_options()], doc)
    setup.fingerprint = {**setup.fingerprint, "draws": [d.overrides() for d in train]}
    cell.storage = f"sqlite:///{(out / 'cells' / cell.key / 'study.db').resolve()}"
    setup.study_name = cell.key
    setup.settings = settings.model_copy(update={"storage": cell.storage, "study": cell.key})
    cell.setup = setup
    cell.steps = round(sc.duration / sc.dt)
    if (out / "cells" / cell.key / "study.db").is_file():  # a study of other settings there: exit 2
        st.find_study(cell.storage, cell.key, setup.fingerprint)
    return cell


def _untuned(cell: Cell, suite: Suite, settings: Any) -> Cell:
    """A cell of a controller with nothing to tune: its scenario's gains, judged on the evaluation draws."""
    from auvctl.app.plan import build_controller, controller_params, vehicle_and_split
    from auvctl.app.tune.evaluate import Evaluator, Problem
    from auvctl.app.tune.objective import reachable_axes
    from auvctl.scenario import load

    try:
        loaded = load(settings.scenario, list(settings.overrides))
        sc = loaded.scenario
        cell.name = sc.name
        gains = controller_params(sc, cell.controller, loaded.file, loaded.text, cli=True).model_dump(mode="json")
        vehicle, split = vehicle_and_split(sc)
        cell.parts = len(vehicle.parts)
        build_controller(sc, cell.controller, split)
        doc = sc.model_dump(mode="json")
        evals = seed_draws(doc, suite.eval_seeds, suite.vary_options())
        axes = reachable_axes(sc)[0] if settings.axes is None else list(settings.axes)
        problem = Problem(doc, cell.controller, (*evals,), (*axes,), (*split.actuated,), settings.model)
        Evaluator(problem)
    except Exception as exc:  # a refusal, or a bug below the league: the cell is out, the league goes on
        return _refused(cell, exc)
    cell.fixed, cell.eval_problem, cell.steps = gains, problem, round(sc.duration / sc.dt)
    cell.note = f"untuned: `{cell.controller}` has no gain to tune, so its scenario's gains are judged"
    return cell


def told(study) -> int:
    """Trials of ``study`` told COMPLETE or PRUNED (a FAIL trial was interrupted and is asked again)."""
    from optuna.trial import TrialState

    return len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.PRUNED)))


@dataclass
class Tuned:
    """A cell's study done (or stopped before the budget was spent); ``trials``: told COMPLETE or PRUNED."""

    result: Any
    trials: int
    interrupted: bool = False
    batches: list[float] = field(default_factory=list)  # wall time of each call [s]


def tune_cell(cell: Cell, should_stop: Callable[[], bool], scoring: Callable[[bool], None]) -> Tuned:
    """Run the cell's study to ``suite.trials`` told trials, one batch per tune call (see the module
    docstring); ``should_stop`` is polled before each batch, ``scoring`` is tune's hook.
    """
    from auvctl.app.tune import study as st
    from auvctl.app.tune.tuner import run

    setup = cell.setup
    full = setup.settings
    (Path(cell.storage.split("///", 1)[1])).parent.mkdir(parents=True, exist_ok=True)
    out = Tuned(None, 0)
    while True:
        done = out.trials if out.result is not None else _told_in(cell)
        k = min(full.batch, full.trials - done)
        if out.result is not None and k <= 0:
            break
        if k > 0 and should_stop():
            out.interrupted = True
            break
        setup.settings = full.model_copy(update={"trials": max(k, 0)})
        setup.lock = st.WriterLock(cell.storage, cell.key)  # run() releases it
        result = run(setup, should_stop, None, scoring)
        out.result, out.trials = result, told(result.study)
        out.batches.append(result.wall_time_s)
        if result.interrupted:
            out.interrupted = True
            break
    setup.settings = full
    return out


def _told_in(cell: Cell) -> int:
    """Trials told in the cell's study so far (0 when it does not exist yet)."""
    import optuna

    from auvctl.app.tune import study as st

    where, existing = st.find_study(cell.storage, cell.key, cell.setup.fingerprint)
    if existing is None:
        return 0
    return told(optuna.load_study(study_name=cell.key, storage=where))


def evaluate_gains(problem, gains: dict[str, Any], objective: Any, client: Any = None) -> list[dict[str, Any]]:
    """Run ``gains`` on every evaluation draw of ``problem`` (on ``client``, one task, if given).

    One row per draw: ``seed``, ``draws`` (the drawn values), ``finished``, ``status`` and each of
    :data:`FIGURES`; a run that did not finish has NaN figures and its status.
    """
    from auvctl.app.tune.evaluate import evaluate as evaluate_chunk

    if client is None:
        outcome = evaluate_chunk(problem, [gains], 1)[0]
    else:
        outcome = client.gather(client.submit(evaluate_chunk, problem, [gains], 1, pure=False))[0]
    rows = []
    terms: list[Any] = list(outcome.terms) or [None] * len(problem.draws)
    for d, t in zip(problem.draws, terms):
        row: dict[str, Any] = {"seed": d.seed, "draws": dict(d.values)}
        if t is None or not t.finished:
            status = t.status if t is not None else (outcome.reason or "not evaluated")
            rows.append(row | {"finished": False, "status": status} | dict.fromkeys(FIGURES, math.nan))
            continue
        figures = {"objective": objective.value(t), "tracking": t.tracking, "rms_error": math.sqrt(t.tracking)}
        rows.append(
            row | {"finished": True, "status": t.status} | figures | {"effort": t.effort, "chattering": t.chattering}
        )
    return rows


__all__ = ["FIGURES", "UNITS", "Cell", "Tuned", "evaluate_gains", "prepare_cell", "seed_draws", "tune_cell"]
