"""The Optuna study of ``auvctl tune`` and its batches (ask/tell).

One batch: ask Optuna for ``batch`` trials, turn each into the controller's gains, score all
candidates x draws in one call of the evaluator (one ``simulate_batch``), then tell every result
in trial order. A candidate the evaluator could not build is told ``PRUNED`` with its ``reason``
user attribute; a finished one is told its objective value(s) (:func:`auvctl.app.tune.objective.combine`).

Samplers (:class:`SamplerKind`): ``tpe`` (Optuna's TPESampler: multivariate, with the constant-liar
strategy so that the trials of one batch spread out; Optuna 5's defaults), ``cmaes`` (CmaEsSampler, one
objective only; its search starts at the centre of the space, Optuna's default, since its ``x0``
is deprecated from Optuna 4.9; the scenario's gains are still trial 0), ``nsga2`` (NSGAIISampler, for two
objectives; population ``clamp(trials // 5, 10, 50)`` from the first call's ``--trials``, so that
it sees about five generations, kept by the study for the calls that continue it). Every sampler
is seeded (:func:`sampler_seed`).

Reproducibility: sampling depends only on the seed, the settings and the values told, and the
trials of a batch are asked and told in a fixed order, so the same seed and settings (including
``batch``) give the same trials. Storage: Optuna's own (in memory, or an RDB URL such as
``sqlite:///tune.db``); a second call with the same storage and study name continues the study,
after checking that it was made with the same settings (:func:`open_study`).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from auvctl.app.tune.evaluate import Outcome
from auvctl.app.tune.objective import Aggregate, Objective, Term, combine
from auvctl.app.tune.space import Space
from auvctl.scenario.errors import ScenarioError
from auvctl.vocab import SamplerKind


class StudyError(ScenarioError):
    """The study cannot be opened or continued as asked (exit 2)."""


FINGERPRINT_ATTR = "auvctl_settings"  # the study user attribute holding the settings it was made with
POPULATION_ATTR = "auvctl_nsga2_population"  # NSGA-II's population, kept so that a continued study keeps it


def _sqlite_pragmas(dbapi_connection, _record) -> None:
    cur = dbapi_connection.cursor()
    cur.execute("PRAGMA journal_mode=WAL")
    cur.execute("PRAGMA synchronous=NORMAL")
    cur.close()


def storage_of(url: str):
    """The Optuna storage for ``url``; an SQLite one in WAL mode with ``synchronous=NORMAL``.

    Optuna writes every suggestion, attribute and result in its own transaction; SQLite's default
    (a rollback journal synced at each commit) made that about 0.5 s a trial on this machine, WAL
    with NORMAL about 0.07 s (docs/tune.md). WAL stays safe against a crash of the process; a power
    loss may lose the last commits, never corrupt the file. The mode is kept in the file (SQLite
    needs a local file system for it).
    """
    import optuna

    if not url.startswith("sqlite:"):
        return url
    from sqlalchemy import event

    storage = optuna.storages.RDBStorage(url)
    event.listen(storage.engine, "connect", _sqlite_pragmas)
    storage.engine.dispose()  # the connections opened so far predate the listener
    return storage


def sampler_seed(seed: int, n_before: int) -> int:
    """The sampler's seed: ``seed`` for a new study; for a study that already holds ``n_before``
    trials, a seed drawn from ``numpy.random.SeedSequence([seed, n_before])`` (so a continued study
    does not replay the first call's random start-up trials).

    Parameters
    ----------
    seed : int
        ``--seed`` (>= 0).
    n_before : int
        Trials the study held before this call (0 for a new study).

    Returns
    -------
    int
        A 32-bit seed when derived, else ``seed``.
    """
    if n_before == 0:
        return int(seed)
    return int(np.random.SeedSequence([int(seed), int(n_before)]).generate_state(1)[0])


def nsga2_population(trials: int) -> int:
    """NSGA-II's population for a study of ``trials`` trials (see the module docstring).

    Parameters
    ----------
    trials : int
        ``--trials`` of the call that creates the study.

    Returns
    -------
    int
        ``trials // 5`` clamped to ``[10, 50]`` (about five generations).
    """
    return int(min(50, max(10, trials // 5)))


def make_sampler(kind: SamplerKind, seed: int, n_objectives: int, population: int):
    """The seeded Optuna sampler ``kind`` (``population``: NSGA-II's; see the module docstring).

    Parameters
    ----------
    kind : SamplerKind
        ``tpe`` (multivariate, constant liar), ``cmaes`` or ``nsga2``.
    seed : int
        The sampler's seed (:func:`sampler_seed`).
    n_objectives : int
        1 or 2; CMA-ES takes only 1.
    population : int
        NSGA-II's population size (:func:`nsga2_population`); unused by the other samplers.

    Returns
    -------
    optuna.samplers.BaseSampler

    Raises
    ------
    StudyError
        CMA-ES asked for two objectives.
    """
    import optuna

    if kind is SamplerKind.TPE:
        return optuna.samplers.TPESampler(seed=seed, multivariate=True, constant_liar=True)
    if kind is SamplerKind.CMAES:
        if n_objectives > 1:
            raise StudyError(
                "--sampler cmaes optimises one objective; give one --objective, or --sampler nsga2|tpe",
                field="--sampler",
            )
        return optuna.samplers.CmaEsSampler(seed=seed, warn_independent_sampling=False)
    return optuna.samplers.NSGAIISampler(seed=seed, population_size=population)


def find_study(storage: str | None, name: str, fingerprint: dict[str, Any]) -> tuple[Any, Any]:
    """Open the storage and find the study ``name`` in it, checking its settings.

    Parameters
    ----------
    storage : str or None
        An Optuna storage URL (``sqlite:///tune.db``: WAL mode, see :func:`storage_of`); None:
        in memory, where there is nothing to find.
    name : str
        The study's name.
    fingerprint : dict of str to Any
        The settings that make trials comparable; must equal the one an existing study was made
        with (its ``auvctl_settings`` user attribute).

    Returns
    -------
    where : optuna storage or None
        What to pass Optuna as ``storage`` (None: in memory).
    existing : optuna.study.StudySummary or None
        The study already there, made with the settings ``fingerprint``.

    Raises
    ------
    StudyError
        The storage cannot be opened, or the study there was made with other settings.
    """
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    if storage is None:
        return None, None
    try:
        where = storage_of(storage)
        summaries = optuna.get_all_study_summaries(where)
    except Exception as exc:  # a bad URL, an unreadable file, a database of another kind
        raise StudyError(f"cannot open the storage {storage!r}: {exc}", field="--storage") from None
    existing = next((s for s in summaries if s.study_name == name), None)
    if existing is not None:
        old = existing.user_attrs.get(FINGERPRINT_ATTR)
        if old != fingerprint:
            diff = sorted(k for k in set(old or {}) | set(fingerprint) if (old or {}).get(k) != fingerprint.get(k))
            raise StudyError(
                f"the study `{name}` in {storage} was made with other settings ({', '.join(diff) or 'none recorded'} "
                "differ), so its trials are not comparable with this call's; give another --study, or the same "
                "settings",
                field="--study",
            )
    return where, existing


def _fail_stale(study) -> None:
    """Tell FAIL the trials an earlier call left RUNNING (it was killed before telling them).

    A study is run by one process at a time; a trial still running when another call opens the
    study can only be a dead call's, and left running it would stay one of TPE's constant lies.
    """
    import optuna
    from optuna.trial import TrialState

    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        optuna.trial.Trial(study, t._trial_id).set_user_attr(
            "reason", "left running by an earlier call that was killed"
        )
        study.tell(t.number, state=TrialState.FAIL)


def open_study(
    storage: str | None,
    name: str,
    n_objectives: int,
    fingerprint: dict[str, Any],
    make: Callable[[int, dict[str, Any]], Any],
):
    """Create the study, or continue the one ``storage`` holds under ``name``.

    A continued study's trials left RUNNING by a killed call are told FAIL first.

    Parameters
    ----------
    storage : str or None
        An Optuna storage URL (``sqlite:///tune.db``); None: in memory.
    name : str
        The study's name.
    n_objectives : int
        1 or 2 (all minimised).
    fingerprint : dict
        The settings that make trials comparable (objectives, space, draws, scenario...); stored
        with a new study, compared with a continued one's.
    make : callable
        ``make(n_before, attrs)`` returns the sampler, given the number of trials already in the
        study and its user attributes (empty for a new study).

    Returns
    -------
    study : optuna.Study
    n_before : int
        Trials the study held before this call (0 for a new study).

    Raises
    ------
    StudyError
        The storage cannot be opened, or the study there was made with other settings.
    """
    import optuna

    where, existing = find_study(storage, name, fingerprint)
    if existing is not None:
        n_before = int(existing.n_trials)
        study = optuna.load_study(study_name=name, storage=where, sampler=make(n_before, dict(existing.user_attrs)))
        _fail_stale(study)
        return study, n_before
    study = optuna.create_study(
        storage=where, study_name=name, directions=["minimize"] * n_objectives, sampler=make(0, {})
    )
    study.set_user_attr(FINGERPRINT_ATTR, fingerprint)
    return study, 0


@dataclass
class BatchReport:
    """What :func:`run_batches` did: trials told by state, batches, whether it was stopped.

    Attributes
    ----------
    told : int
        Trials of the batches that were scored and told (``complete + pruned``).
    complete : int
        Trials told COMPLETE with their objective value(s), penalised draws included.
    pruned : int
        Trials told PRUNED: the candidate could not be built (its ``reason`` user attribute).
    failed : int
        Trials told FAIL because scoring their batch raised (an interrupt).
    batches : int
        Batches scored and told.
    stopped : bool
        ``should_stop`` turned true before all ``n_trials`` were told.
    failed_draws : int
        Draws, over all complete trials, that diverged or failed (each penalised).
    """

    told: int = 0
    complete: int = 0
    pruned: int = 0
    failed: int = 0
    batches: int = 0
    stopped: bool = False
    failed_draws: int = 0


def _tell(study, trial, params: dict[str, Any], outcome: Outcome, objectives, aggregate, penalty, rep) -> None:
    from optuna.trial import TrialState

    if outcome.pruned:
        trial.set_user_attr("reason", outcome.reason)
        study.tell(trial, state=TrialState.PRUNED)
        rep.pruned += 1
        return
    values, failed = combine(objectives, outcome.terms, aggregate, penalty)
    done = [t for t in outcome.terms if t.finished]
    score: dict[str, Any] = {str(term): (aggregate([t.get(term) for t in done]) if done else None) for term in Term}
    score.update(draws=len(outcome.terms), failed_draws=failed)
    trial.set_user_attr("score", score)  # one attribute: each is one write to an RDB storage
    if failed:
        statuses = sorted({t.status for t in outcome.terms if not t.finished})
        trial.set_user_attr("reason", f"{failed} of {len(outcome.terms)} draw(s) {'/'.join(statuses)}: penalised")
    rep.failed_draws += failed
    study.tell(trial, values if len(objectives) > 1 else values[0])
    rep.complete += 1


def run_batches(
    study,
    space: Space,
    evaluate: Callable[[list[dict[str, Any]]], list[Outcome]],
    n_trials: int,
    batch: int,
    objectives: Sequence[Objective],
    aggregate: Aggregate,
    penalty: float,
    should_stop: Callable[[], bool] = lambda: False,
    on_batch: Callable[[BatchReport], None] | None = None,
    report: BatchReport | None = None,
) -> BatchReport:
    """Ask, score and tell ``n_trials`` trials in batches of ``batch`` (see the module docstring).

    ``should_stop`` is checked before each batch: when it turns true the loop ends after the
    batch under way, every trial of which has been told. If ``evaluate`` raises (a second Ctrl-C),
    the batch's trials are told ``FAIL`` with the reason "interrupted" before the error goes on,
    so the storage never keeps trials left running. ``report`` (updated in place, also when an
    exception ends the loop) counts what was told.

    Parameters
    ----------
    study : optuna.Study
        The study (:func:`open_study`); its enqueued trials are asked first.
    space : Space
        The search space: it suggests each trial's parameters and turns them into gains.
    evaluate : callable
        ``evaluate(candidates) -> outcomes``: one :class:`~auvctl.app.tune.evaluate.Outcome` per
        gain table, in order (an :class:`~auvctl.app.tune.evaluate.Evaluator` or a
        :class:`~auvctl.app.tune.parallel.DaskPool`).
    n_trials : int
        Trials to tell in this call (the last batch is shorter if need be).
    batch : int
        Trials asked and scored together (>= 1); part of what a seed reproduces.
    objectives : sequence of Objective
        One (the trial is told a scalar) or two (a Pareto front).
    aggregate : Aggregate
        How a candidate's draws combine.
    penalty : float
        Added to every objective per draw that did not finish.
    should_stop : callable
        ``should_stop() -> bool``, polled before each batch (default: never).
    on_batch : callable, optional
        ``on_batch(report)``, called after each batch is told (the progress bar).
    report : BatchReport, optional
        The report to update in place (default a new one); passing one keeps the counts when an
        exception ends the loop.

    Returns
    -------
    BatchReport
        ``report``, updated.

    Raises
    ------
    BaseException
        Whatever ``evaluate`` raised (e.g. :class:`KeyboardInterrupt`), after the batch's
        trials were told FAIL.
    """
    from optuna.trial import TrialState

    rep = report if report is not None else BatchReport()
    while rep.told < n_trials:
        if should_stop():
            rep.stopped = True
            break
        k = min(batch, n_trials - rep.told)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # optuna's notices (experimental features, independent sampling)
            trials = [study.ask() for _ in range(k)]
            params = [space.suggest(t) for t in trials]
        try:
            outcomes = evaluate([space.gains(p) for p in params])
        except BaseException:
            for t in trials:
                t.set_user_attr("reason", "interrupted before it was scored")
                study.tell(t, state=TrialState.FAIL)
            rep.failed += len(trials)
            raise
        for t, p, o in zip(trials, params, outcomes):
            _tell(study, t, p, o, objectives, aggregate, penalty, rep)
        rep.told += k
        rep.batches += 1
        if on_batch is not None:
            on_batch(rep)
    return rep


def best_so_far(study) -> float | None:
    """The best value of a one-objective study (None before any trial completed).

    Parameters
    ----------
    study : optuna.Study
        A study of one objective (minimised).

    Returns
    -------
    float or None
        The least value of its COMPLETE trials (penalised ones included).
    """
    from optuna.trial import TrialState

    vals = [t.value for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))]
    return min(vals) if vals else None


__all__ = [
    "FINGERPRINT_ATTR",
    "POPULATION_ATTR",
    "BatchReport",
    "SamplerKind",
    "StudyError",
    "best_so_far",
    "find_study",
    "make_sampler",
    "nsga2_population",
    "open_study",
    "run_batches",
    "sampler_seed",
]
