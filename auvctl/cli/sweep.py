"""``auvctl sweep``: Monte Carlo over parameters, grids over gains, locally or on Dask."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Annotated

import typer

from auvctl.cli.common import fail, user_errors


def register(app: typer.Typer) -> None:
    app.command("sweep")(sweep)


def sweep(
    scenario: Annotated[str, typer.Argument(help="a scenario name (see `auvctl scenarios`) or a path to a .toml file")],
    controller: Annotated[
        str, typer.Option("--controller", "-c", help="openloop, backstepping, hsmc, ...")
    ] = "openloop",
    runs: Annotated[int, typer.Option("--runs", "-n", min=1, help="draws per grid point")] = 100,
    seed: Annotated[int, typer.Option("--seed", min=0, help="seed of the generator every draw comes from")] = 0,
    vary: Annotated[
        list[str] | None,
        typer.Option("--vary", help="PATH=10% (relative) or PATH=0.5 (absolute), e.g. vehicle.m=10% (repeatable)"),
    ] = None,
    grid: Annotated[
        list[str] | None,
        typer.Option(
            "--grid", help="PATH=v1,v2,... e.g. controllers.hsmc.k=1,2,5; several make a cartesian product (repeatable)"
        ),
    ] = None,
    set_: Annotated[
        list[str] | None,
        typer.Option("--set", "-s", help="override a field of the nominal scenario: dotted.path=value (repeatable)"),
    ] = None,
    distribution: Annotated[
        str, typer.Option("--distribution", help="uniform: within +-spread; normal: spread is one standard deviation")
    ] = "uniform",
    noise_seed: Annotated[
        str,
        typer.Option(
            "--noise-seed", help="scenario (keep noise.seed), random (one per draw) or an integer S (draw d gets S + d)"
        ),
    ] = "scenario",
    out: Annotated[
        Path | None,
        typer.Option("--out", "-o", help="sweep directory (default logs/sweep-<scenario>-<controller>-<UTC time>/)"),
    ] = None,
    force: Annotated[
        bool, typer.Option("--force", help="replace auvctl's files in an existing --out directory")
    ] = False,
    chunk_size: Annotated[int, typer.Option("--chunk-size", min=1, help="runs per batch (and per Dask task)")] = 50,
    threads: Annotated[
        int | None, typer.Option("--threads", min=1, help="threads of a local batch (default: all CPUs)")
    ] = None,
    dask: Annotated[
        str | None, typer.Option("--dask", help="address of a Dask scheduler, e.g. tcp://host:8786")
    ] = None,
    workers: Annotated[
        int | None, typer.Option("--workers", min=1, help="start a local Dask cluster with N worker processes")
    ] = None,
    metrics: Annotated[
        str,
        typer.Option(
            "--metrics",
            help="full (auvctl.metrics.tracking_metrics per run) or light (final/max/RMS error only, less memory)",
        ),
    ] = "full",
    band: Annotated[
        float, typer.Option("--band", min=0.0, max=1.0, help="settling band as a fraction (0.02 = 2 %)")
    ] = 0.02,
    no_plot: Annotated[bool, typer.Option("--no-plot", help="do not write hist.png")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="print summary.json to stdout instead of the table")] = False,
) -> None:
    """Run SCENARIO many times with drawn parameters and/or a grid of gains.

    Writes runs.csv (a row per run), summary.json (mean, std, p5/p50/p95 per metric and
    divergence rate, per grid point), sweep.json (the manifest) and hist.png into the sweep
    directory. Exit codes: 0 done (whatever the runs' statuses), 2 invalid input.
    """
    from rich.console import Console

    from auvctl import sweep as sw
    from auvctl.manifest import make_run_dir, software, utc_iso, utc_stamp, write_json_atomic
    from auvctl.scenario import load

    console = Console(stderr=as_json)
    if metrics not in ("full", "light"):
        fail(f"--metrics must be full or light, got {metrics!r}")
    if dask and workers:
        fail("give --dask ADDRESS or --workers N, not both")
    if noise_seed not in ("scenario", "random"):
        try:
            noise_seed_v: str | int = int(noise_seed)
        except ValueError:
            fail(f"--noise-seed must be scenario, random or an integer, got {noise_seed!r}")
    else:
        noise_seed_v = noise_seed
    with user_errors():
        loaded = load(scenario, set_ or [])
        nominal = loaded.scenario.model_dump(mode="json")
        vary_specs = sw.resolve_vary([sw.VarySpec.parse(v) for v in vary or []], nominal)
        grid_specs = [sw.GridSpec.parse(g) for g in grid or []]
        specs = sw.plan(nominal, runs, seed, vary_specs, grid_specs, distribution, noise_seed_v)
        # the nominal scenario must build for this controller (else nothing can run)
        from auvctl.runner import build

        build(loaded.scenario, controller, loaded.file)
        name = loaded.scenario.name
        run_dir = make_run_dir(out, f"sweep-{name}-{controller}-{utc_stamp()}", force=force)

    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    started = utc_iso()
    t0 = time.perf_counter()
    with Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=console,
        transient=False,
    ) as bar:
        task = bar.add_task(f"{name} x {controller}", total=len(specs))
        with user_errors():
            result = sw.execute(
                nominal,
                controller,
                specs,
                chunk_size=chunk_size,
                metrics=metrics,
                band=band,
                threads=threads,
                dask_address=dask,
                workers=workers,
                progress=lambda k: bar.advance(task, k),
            )
    wall = time.perf_counter() - t0
    summary = sw.summarize(result.rows, grid_specs, vary_specs)
    sw.write_csv(run_dir / "runs.csv", result.rows, grid_specs, vary_specs)
    (run_dir / "summary.json").write_text(sw.dumps(summary) + "\n", encoding="utf-8")
    files = ["runs.csv", "summary.json"]
    if not no_plot:
        sw.plot(run_dir / "hist.png", result.rows, f"{name} x {controller}: final |error|, {len(specs)} runs")
        files.append("hist.png")
    manifest = {
        "kind": "sweep",
        "command": sys.argv,
        "scenario": name,
        "scenario_file": str(loaded.file) if loaded.file else None,
        "overrides": list(loaded.overrides),
        "controller": controller,
        "runs_per_grid_point": runs,
        "runs_total": len(specs),
        "seed": seed,
        "distribution": distribution,
        "noise_seed": noise_seed_v,
        "vary": [
            {
                "spec": v.text(),
                "path": v.path,
                "spread": v.spread,
                "relative": v.relative,
                "nominal": v.nominal,
                "half_width": v.half_width,
            }
            for v in vary_specs
        ],
        "grid": [{"spec": g.text(), "path": g.path, "values": list(g.values)} for g in grid_specs],
        "metrics": metrics,
        "band": band,
        "engine": "compiled",
        "executor": result.executor,
        "counts": {s: sum(1 for r in result.rows if r["status"] == s) for s in sw.STATUSES},
        "nominal_scenario": nominal,
        "software": software() | _dask_version(result.executor),
        "started_utc": started,
        "finished_utc": utc_iso(),
        "wall_time_s": round(wall, 4),
        "files": [*files, "sweep.json"],
    }
    write_json_atomic(run_dir / "sweep.json", sw.json_safe(manifest))
    if as_json:
        typer.echo(sw.dumps(summary))
        return
    _print_summary(console, summary, run_dir, wall, len(specs))


def _dask_version(executor: dict) -> dict:
    if executor.get("executor") != "dask":
        return {}
    from importlib.metadata import version

    return {"dask": version("dask"), "distributed": version("distributed")}


def _print_summary(console, summary: dict, run_dir: Path, wall: float, n: int) -> None:
    from rich.table import Table

    for g in summary["groups"]:
        c = g["counts"]
        head = f"grid point {g['grid_point']} {g['grid']}: " if g["grid"] else ""
        rate = g["divergence_rate"]
        console.print(
            f"[bold]{head}[/]{g['runs']} runs: {c['ok']} ok, {c['diverged']} diverged, {c['invalid']} invalid"
            + (f"; divergence rate {100 * rate:.1f} %" if rate is not None else "")
        )
        t = Table(show_header=True, header_style="bold", box=None, pad_edge=False)
        for col in ("metric", "mean", "std", "p5", "p50", "p95"):
            t.add_column(col, justify="left" if col == "metric" else "right")
        for key, s in g["metrics"].items():
            if not any(key.endswith(sfx) for sfx in ("_final", "_max", "_rms")) or s["n"] == 0:
                continue
            t.add_row(key, *(f"{s[k]:.4g}" for k in ("mean", "std", "p5", "p50", "p95")))
        console.print(t)
    console.print(f"{n} runs in {wall:.2f} s -> {run_dir} (runs.csv, summary.json, sweep.json)")
