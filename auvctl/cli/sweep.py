"""``auvctl sweep``: Monte Carlo over parameters, grids over gains, locally or on Dask."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from auvctl.cli.common import ControllerOpt, ForceOpt, OverridesOpt, ScenarioArg, fail, user_errors
from auvctl.metrics.defaults import DEFAULT_BAND
from auvctl.vocab import Distribution, ModelChoice, SweepMetrics


def sweep(
    scenario: ScenarioArg,
    controller: ControllerOpt = None,
    runs: Annotated[int, typer.Option("--runs", "-n", min=1, help="draws per grid point")] = 100,
    seed: Annotated[int, typer.Option("--seed", min=0, help="seed of the generator every draw comes from")] = 0,
    vary: Annotated[
        list[str] | None,
        typer.Option(
            "--vary",
            metavar="PATH=SPREAD",
            help="PATH=10% (relative) or PATH=0.5 (absolute), e.g. vehicle.m=10% (repeatable)",
        ),
    ] = None,
    grid: Annotated[
        list[str] | None,
        typer.Option(
            "--grid",
            metavar="PATH=V1,V2,...",
            help="PATH=v1,v2,... e.g. controllers.hsmc.k=1,2,5; several make a cartesian product (repeatable)",
        ),
    ] = None,
    set_: OverridesOpt = None,
    distribution: Annotated[
        Distribution,
        typer.Option("--distribution", help="uniform: within +-spread; normal: spread is one standard deviation"),
    ] = Distribution.UNIFORM,
    model: Annotated[
        ModelChoice,
        typer.Option(
            "--model",
            help="the vehicle the controller is built on when --vary draws vehicle.*: nominal (the scenario's; "
            "the drawn vehicle is the plant) or drawn (the controller knows each drawn vehicle)",
        ),
    ] = ModelChoice.NOMINAL,
    noise_seed: Annotated[
        str,
        typer.Option(
            "--noise-seed",
            metavar="scenario|random|S",
            help="scenario (keep noise.seed), random (one per draw) or an integer S (draw d gets S + d)",
        ),
    ] = "scenario",
    out: Annotated[
        Path | None,
        typer.Option(
            "--out",
            "-o",
            metavar="DIR",
            help="sweep directory (default logs/sweep-<scenario>-<controller>-<UTC time>/)",
        ),
    ] = None,
    force: ForceOpt = False,
    chunk_size: Annotated[
        int | None, typer.Option("--chunk-size", min=1, help="runs per batch and per Dask task (default: automatic)")
    ] = None,
    threads: Annotated[
        int | None, typer.Option("--threads", min=1, help="threads of a local batch (default: all CPUs)")
    ] = None,
    dask: Annotated[
        str | None,
        typer.Option(
            "--dask",
            metavar="ADDRESS",
            help="address of a Dask scheduler, e.g. tcp://host:8786: pays when its workers have more cores than this "
            "machine (each chunk's results come back as rows, not trajectories)",
        ),
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option(
            "--workers",
            min=1,
            metavar="N",
            help="start a local Dask cluster with N worker processes; it costs 1.5-3 s to start and gains nothing on "
            "one machine over the default (threads of one batch, no start-up): use it to test a --dask setup",
        ),
    ] = None,
    metrics: Annotated[
        SweepMetrics,
        typer.Option(
            "--metrics",
            help="full (auvctl.metrics.tracking_metrics per run) or light (final/max/RMS error only, less memory)",
        ),
    ] = SweepMetrics.FULL,
    band: Annotated[
        float, typer.Option("--band", min=0.0, max=1.0, help="settling band as a fraction (0.02 = 2 %)")
    ] = DEFAULT_BAND,
    no_plot: Annotated[bool, typer.Option("--no-plot", help="do not write hist.png")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="print summary.json to stdout instead of the table")] = False,
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="no progress bar; print only the sweep directory")
    ] = False,
) -> None:
    """Run SCENARIO many times with drawn parameters and/or a grid of gains.

    Writes runs.csv (a row per run), summary.json (mean, std, p5/p50/p95 per metric and
    divergence rate, per grid point), sweep.json (the manifest) and hist.png into the sweep
    directory. Exit codes: 0 done (whatever the runs' statuses), 2 invalid input.
    """
    from auvctl.app.sweep import SweepOptions, plan_sweep, run_sweep
    from auvctl.app.sweep.files import dumps
    from auvctl.cli.output import console as make_console
    from auvctl.scenario import load

    console = make_console(stderr=as_json)
    if noise_seed not in ("scenario", "random"):
        try:
            noise_seed_v: str | int = int(noise_seed)
        except ValueError:
            fail(f"--noise-seed must be scenario, random or an integer, got {noise_seed!r}")
    else:
        noise_seed_v = noise_seed
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from auvctl.app.plan import resolve_controller

    with user_errors():
        loaded = load(scenario, set_ or [])
        controller = resolve_controller(loaded.scenario, controller, loaded.file, loaded.text)
        options = SweepOptions(
            runs=runs, seed=seed, vary=tuple(vary or ()), grid=tuple(grid or ()), distribution=distribution,
            model=model, noise_seed=noise_seed_v, metrics=metrics, band=band, chunk_size=chunk_size, threads=threads,
            workers=workers, dask=dask, plot=not no_plot, out=out, force=force,
        )  # fmt: skip
        with Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            TimeRemainingColumn(),
            console=console,
            transient=False,
            disable=quiet,
        ) as bar:
            plan = plan_sweep(loaded, controller, options)  # planned once: the bar's total is runs x grid points
            task = bar.add_task(f"{loaded.scenario.name} x {controller}", total=len(plan.runs))
            outcome = run_sweep(loaded, controller, options, progress=lambda k: bar.advance(task, k), plan=plan)
    if quiet:
        typer.echo(str(outcome.out_dir))
    elif as_json:
        typer.echo(dumps(outcome.summary))
    else:
        _print_summary(console, outcome.summary, outcome.out_dir, outcome.wall_time_s, len(outcome.rows), outcome.files)
    if outcome.status != "ok":
        typer.echo(f"sweep {outcome.status}: {outcome.manifest.get('message', '')}", err=True)
    raise typer.Exit(outcome.exit_code)


def grid_label(grid: dict[str, object]) -> str:
    """A grid point as the command line wrote it, e.g. ``controllers.hsmc.k1=0.5 controllers.hsmc.k2=1``.

    Parameters
    ----------
    grid : dict
        Path -> value of one grid point (a summary group's ``grid``).

    Returns
    -------
    str
        ``path=value`` pairs separated by spaces.
    """
    return " ".join(f"{path}={value}" for path, value in grid.items())


def metric_unit(key: str) -> str:
    """The unit of a sweep metric column such as ``x_final`` or ``psi_rms`` (its axis's; ``e3d_*``: m).

    Parameters
    ----------
    key : str
        A metric name of summary.json, ``<axis>_<statistic>``.

    Returns
    -------
    str
        ``m``, ``rad``, or ``""`` for a key without a known axis.
    """
    from auvctl.report.summary import AXIS_UNITS

    axis = key.rsplit("_", 1)[0]
    return "m" if axis == "e3d" else AXIS_UNITS.get(axis, "")


def _print_summary(console, summary: dict, run_dir: Path, wall: float, n: int, files: list[str]) -> None:
    from rich.markup import escape

    from auvctl.cli.output import table

    for g in summary["groups"]:
        c = g["counts"]
        head = f"grid point {g['grid_point']} ({escape(grid_label(g['grid']))}): " if g["grid"] else ""
        rate = g["divergence_rate"]
        console.print(
            f"[bold]{head}[/]{g['runs']} runs: {c['ok']} ok, {c['diverged']} diverged, {c['invalid']} invalid"
            + (f"; divergence rate {100 * rate:.1f} %" if rate is not None else "")
        )
        t = table(console, show_header=True, header_style="bold", box=None, pad_edge=False, padding=(0, 2))
        for col in ("metric", "unit", "mean", "std", "p5", "p50", "p95"):
            t.add_column(col, justify="left" if col in ("metric", "unit") else "right")
        for key, s in g["metrics"].items():
            if not any(key.endswith(sfx) for sfx in ("_final", "_max", "_rms")) or s["n"] == 0:
                continue
            t.add_row(key, metric_unit(key), *(f"{s[k]:.4g}" for k in ("mean", "std", "p5", "p50", "p95")))
        console.print(t)
    console.print(f"{n} runs in {wall:.2f} s -> {run_dir}")
    for name in files:
        console.print(f"    {name}")
