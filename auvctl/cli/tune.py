"""``auvctl tune``: gains found by optimisation (Optuna), robust over drawn parameters if asked."""

from __future__ import annotations

import signal
import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from auvctl.cli.common import ForceOpt, OverridesOpt, ScenarioArg, fail, user_errors
from auvctl.vocab import Distribution, ModelChoice, SamplerKind


def tune(
    scenario: ScenarioArg,
    controller: Annotated[
        str, typer.Option("--controller", "-c", metavar="NAME", help="the controller to tune: hsmc, backstepping")
    ],
    trials: Annotated[int, typer.Option("--trials", "-n", min=1, help="trials to run in this call")] = 100,
    seed: Annotated[int, typer.Option("--seed", min=0, help="seed of the sampler and of the draws")] = 0,
    objective: Annotated[
        list[str] | None,
        typer.Option(
            "--objective",
            metavar="TERM=WEIGHT,...",
            help="TERM=WEIGHT,... over tracking, effort, chattering (default tracking=1); "
            "give it twice for two objectives (a Pareto front)",
        ),
    ] = None,
    robust: Annotated[
        list[str] | None,
        typer.Option(
            "--robust",
            metavar="PATH=SPREAD",
            help="score over draws of PATH=10% (relative) or PATH=0.5 (absolute) (repeatable)",
        ),
    ] = None,
    draws: Annotated[
        int | None, typer.Option("--draws", min=1, help="draws per candidate (default 8 with --robust, else 1)")
    ] = None,
    aggregate: Annotated[
        str, typer.Option("--aggregate", metavar="mean|pQ", help="over the draws: mean, or pQ (e.g. p90)")
    ] = "mean",
    distribution: Annotated[
        Distribution, typer.Option("--distribution", help="uniform within +-spread, or normal with spread = 1 std")
    ] = Distribution.UNIFORM,
    model: Annotated[
        ModelChoice,
        typer.Option(
            "--model",
            help="the vehicle the controller is built on when --robust draws vehicle.*: nominal (the scenario's; "
            "the drawn vehicle is the plant) or drawn (the controller knows each drawn vehicle)",
        ),
    ] = ModelChoice.NOMINAL,
    space: Annotated[
        list[str] | None,
        typer.Option(
            "--space",
            metavar="PATH=RANGE",
            help="controllers.NAME.GAIN[.AXIS]=LOW:HIGH[:log], =VALUE (held) or =A,B,... (choices) (repeatable)",
        ),
    ] = None,
    sampler: Annotated[
        SamplerKind | None,
        typer.Option("--sampler", help="tpe, cmaes or nsga2 (default tpe; nsga2 for two objectives)"),
    ] = None,
    batch: Annotated[int, typer.Option("--batch", min=1, help="trials asked and scored together")] = 8,
    storage: Annotated[
        str | None,
        typer.Option("--storage", metavar="URL", help="Optuna storage URL, e.g. sqlite:///tune.db (resumable)"),
    ] = None,
    study: Annotated[
        str | None, typer.Option("--study", metavar="NAME", help="study name (default <scenario>-<controller>)")
    ] = None,
    axes: Annotated[
        str | None,
        typer.Option(
            "--axes", metavar="AXIS,AXIS,...", help="tracking axes, e.g. x,y (default: those the model can reach)"
        ),
    ] = None,
    penalty: Annotated[
        float, typer.Option("--penalty", help="added per failed (diverged) draw to every objective")
    ] = 1e6,
    set_: OverridesOpt = None,
    threads: Annotated[
        int | None, typer.Option("--threads", min=1, help="threads of a local batch (default: all CPUs)")
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option(
            "--workers",
            min=1,
            metavar="N",
            help="score batches on a local Dask cluster of N processes (start-up 1.5-3 s; on one machine the "
            "default threads are as fast: use it to test a --dask setup)",
        ),
    ] = None,
    dask: Annotated[
        str | None, typer.Option("--dask", metavar="ADDRESS", help="score batches on the Dask scheduler ADDRESS")
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option(
            "--out", "-o", metavar="DIR", help="tune directory (default logs/tune-<scenario>-<controller>-<UTC time>/)"
        ),
    ] = None,
    force: ForceOpt = False,
    no_plot: Annotated[bool, typer.Option("--no-plot", help="do not write history.png, pareto.png")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="no progress bar; print only the directory")] = False,
) -> None:
    """Tune a controller's gains on SCENARIO with Optuna (docs/tune.md).

    Writes tune.json, trials.csv, best.toml (the scenario with the best gains, runnable as is)
    and history.png (pareto.png for two objectives) into the tune directory. Ctrl-C stops after
    the batch under way, keeping every finished trial. Exit codes: 0 done, 1 no trial finished,
    2 invalid input, 130 interrupted.
    """
    from auvctl.app.files import output_dir, release
    from auvctl.app.manifest import utc_iso, utc_stamp
    from auvctl.app.tune.outputs import TUNE_FILES, best_trial, write_all
    from auvctl.app.tune.tuner import TuneSettings, default_out_name, prepare, run
    from auvctl.cli.output import console as make_console

    console = make_console(stderr=True)
    axes_t = tuple(a.strip() for a in axes.split(",") if a.strip()) if axes is not None else None
    settings = TuneSettings(
        scenario=scenario,
        controller=controller,
        trials=trials,
        seed=seed,
        objectives=tuple(objective or ("tracking=1",)),
        robust=tuple(robust or ()),
        draws=draws,
        aggregate=aggregate,
        distribution=distribution.value,
        model=model.value,
        storage=storage,
        study=study,
        sampler=sampler.value if sampler is not None else None,
        batch=batch,
        space=tuple(space or ()),
        overrides=tuple(set_ or ()),
        axes=axes_t,
        penalty=penalty,
        threads=threads,
        workers=workers,
        dask=dask,
    )
    with user_errors():
        setup = prepare(settings)
        run_dir = output_dir(out, default_out_name(setup, utc_stamp()), None, force, "tune directory", TUNE_FILES)
    if not quiet:
        _print_setup(console, setup)

    stop = {"asked": False}

    def on_sigint(signum, frame):
        if stop["asked"]:
            raise KeyboardInterrupt
        stop["asked"] = True
        console.print("[yellow]Ctrl-C: stopping after the batch under way (again to stop now)[/]")

    previous = signal.signal(signal.SIGINT, on_sigint)
    started = utc_iso()
    try:
        with user_errors(), _progress(console, quiet, settings.trials, setup) as advance:
            result = run(setup, should_stop=lambda: stop["asked"], on_batch=advance)
        files = write_all(run_dir, result, sys.argv, started, plots=not no_plot)  # a first Ctrl-C here waits
    finally:
        signal.signal(signal.SIGINT, previous)
        release(run_dir)
    best = best_trial(result)
    if quiet:
        typer.echo(str(run_dir))
    else:
        _print_result(console, result, best, run_dir, files)
    if result.interrupted:
        raise typer.Exit(130)
    if best is None:
        first = next((t for t in result.study.trials if t.user_attrs.get("reason")), None)
        why = f"; trial {first.number}: {first.user_attrs['reason']}" if first is not None else ""
        fail(f"no trial finished (every reason is in {run_dir / 'trials.csv'}){why}", 1)


def _print_setup(console, setup) -> None:
    left = "; ".join(f"{a} left out: {why}" for a, why in setup.left_out.items())
    console.print(
        f"[bold]{setup.loaded.scenario.name} x {setup.settings.controller}[/]: tracking on {', '.join(setup.axes)} "
        f"(from {setup.axes_source})" + (f"; {left}" if left else "")
    )
    dims = setup.space.dimensions
    console.print(
        f"{len(dims)} dimensions ({', '.join(d.name for d in dims)}); held: "
        + (", ".join(f"{g}={v}" for g, v in setup.space.held.items()) or "none")
        + f"; {len(setup.problem.draws)} draw(s) per candidate; sampler {setup.sampler.value}"
    )
    if setup.start_note:
        console.print(f"the scenario's gains: {setup.start_note}")


class _progress:
    """A rich progress bar with the best value so far, off when stderr is not a terminal or --quiet."""

    def __init__(self, console, quiet: bool, total: int, setup):
        self.enabled = not quiet and console.is_terminal
        self.console, self.total, self.setup = console, total, setup
        self.bar: Any = None

    def __enter__(self):
        if not self.enabled:
            return None
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        self.bar = Progress(
            TextColumn("[bold]tune"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[best]}"),
            TimeElapsedColumn(),
            console=self.console,
        )
        self.bar.__enter__()
        self.task = self.bar.add_task("tune", total=self.total, best="")
        return self.advance

    def advance(self, report, study) -> None:
        """After a batch: the trials told and the best value so far."""
        from auvctl.app.tune.study import best_so_far

        if len(self.setup.objectives) == 1:
            b = best_so_far(study)
            text = f"best {b:.5g}" if b is not None else "no trial finished yet"
        else:
            text = f"Pareto front {len(study.best_trials)}"
        self.bar.update(self.task, completed=report.told, best=text)

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.__exit__(*exc)
        return False


def _short(v: Any) -> str:
    """A gain to 4 significant digits (a list item by item)."""
    if isinstance(v, list):
        return "[" + ", ".join(_short(x) for x in v) + "]"
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def _print_result(console, result, best, run_dir: Path, files: list[str]) -> None:
    rep = result.report
    head = "interrupted" if result.interrupted else "done"
    console.print(
        f"{head}: {rep.told} trials in {result.wall_time_s:.1f} s ({rep.complete} complete, {rep.pruned} pruned, "
        f"{rep.failed} failed; {rep.failed_draws} failed draws penalised); study `{result.setup.study_name}` "
        f"holds {len(result.study.trials)}"
    )
    if best is not None:
        gains = result.setup.space.tuned_gains(best.params)
        shown = ", ".join(f"{g}={_short(v)}" for g, v in gains.items())
        values = ", ".join(f"{v:.6g}" for v in best.values)
        console.print(f"best: trial {best.number}, objective {values}: {shown}")
    console.print(f"-> {run_dir} ({', '.join(files)})")
